"""The mesh of B_R(z_bar) (19) and the evaluation of the exact walking-arc map (17) on it.

The nodes are an n x n tensor grid covering the box edge to edge (the paper: 20 x 20 = 400, Fig. 3);
the held-out check points are the (n-1)^2 cell centres, never used for the fit. Primitives are
indexed p = 0, 1, ... (the paper's R_1, R_2, ...). ``waf(p, Z)`` is the vectorised exact map.
"""

from __future__ import annotations

import pickle
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..arc import FIELDS, ArcBatch, ArcMap
from ..errors import ConfigError, DriftlessError
from .box import Box
from ..sweep import Engine


@dataclass(frozen=True)
class Mesh:
    """n x n nodes on ``box`` and the (n-1)^2 cell centres as held-out check points."""

    box: Box
    n: int = 20

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 2:
            raise ConfigError(f"mesh_n: expected an integer >= 2, got {self.n!r}", "mesh_n", self.n)

    @cached_property
    def nodes(self) -> np.ndarray:
        """The n x n mesh nodes on the box, (n^2, 2) states (rad/s)."""
        return self._grid(np.linspace(-1.0, 1.0, self.n))

    @cached_property
    def check(self) -> np.ndarray:
        """The (n-1)^2 cell centres, held out from the fit, (m, 2) states (rad/s)."""
        g = np.linspace(-1.0, 1.0, self.n)
        return self._grid(0.5 * (g[1:] + g[:-1]))

    def _grid(self, g: np.ndarray) -> np.ndarray:
        u1, u2 = np.meshgrid(g, g, indexing="ij")
        return np.array(self.box.center) + self.box.radius * np.column_stack([u1.ravel(), u2.ravel()])


MESH_CHUNK = 128  # nodes per task (about 40 ms: well above a Dask task's ~3 ms overhead); fixed, never set by the engine


def _picklable(obj) -> bool:
    try:
        pickle.dumps(obj)
    except Exception:  # pickling can fail with many exception types
        return False
    return True


def _mesh_task(waf: ArcMap, p: int, nodes: np.ndarray) -> ArcBatch:
    """One chunk of the mesh: (17) at ``nodes`` for primitive p (a Dask task)."""
    return ArcBatch.checked(waf(p, nodes), len(nodes), p)


def evaluate_mesh(waf: ArcMap, n_primitives, nodes, progress: bool = True, engine=None) -> tuple[ArcBatch, ...]:
    """Exact actions A_p(z) (17) at ``nodes`` ((n, 2)) for p = 0..n_primitives-1; ``n_primitives``
    may also be the primitives' names.

    The nodes go out in chunks of MESH_CHUNK, one task per chunk and primitive, to ``engine``
    (``sweep.Engine``; default: this process). A distributed engine needs a picklable ``waf``
    (``control.stride_map.StrideMaps`` is one); an unpicklable one is evaluated here, with a warning.

    Args:
        waf: the exact map, ``(p, Z) -> ArcBatch``.
        n_primitives: the number of primitives, or their names.
        nodes: (n, 2) states (rad/s).
        progress: show a progress bar.
        engine: where the tasks run.
    Returns:
        One ArcBatch per primitive.
    """
    engine = engine or Engine()
    nodes = np.asarray(nodes, dtype=float).reshape(-1, 2)
    if len(nodes) == 0:
        raise DriftlessError("evaluate_mesh: no nodes")
    if engine.distributed and not _picklable(waf):
        warnings.warn("exact map cannot be pickled; evaluating the mesh in this process", stacklevel=2)
        engine = Engine()
    names = tuple(n_primitives) if not isinstance(n_primitives, int) else \
        tuple(f"R{p + 1}" for p in range(n_primitives))
    chunks = [nodes[i:i + MESH_CHUNK] for i in range(0, len(nodes), MESH_CHUNK)]
    tasks = [(p, c) for p in range(len(names)) for c in chunks]
    parts = engine.map(_mesh_task, tasks, shared=(waf,), desc=f"mesh {'/'.join(names)}", progress=progress,
                       sizes=[len(c) for _, c in tasks], unit="node")
    return tuple(ArcBatch.concat(parts[p * len(chunks):(p + 1) * len(chunks)]) for p in range(len(names)))


@dataclass(frozen=True, eq=False)
class MeshValues:
    """Exact actions (17) per primitive at the mesh nodes and at the held-out check points."""

    mesh: Mesh
    primitives: tuple[str, ...]
    nodes: tuple[ArcBatch, ...]
    check: tuple[ArcBatch, ...]

    def to_dict(self) -> dict:
        """JSON-friendly form (inverse of ``from_dict``)."""
        def arcs(batches):
            return [{f: getattr(b, f).tolist() for f in FIELDS} for b in batches]
        return {"center": list(self.mesh.box.center), "radius": self.mesh.box.radius, "n": self.mesh.n,
                "primitives": list(self.primitives), "nodes": arcs(self.nodes), "check": arcs(self.check)}

    @classmethod
    def from_dict(cls, data: dict) -> "MeshValues":
        """MeshValues from ``to_dict``'s output.

        Args:
            data: the dict.
        Returns:
            MeshValues.
        Raises:
            ConfigError: malformed or inconsistent data.
        """
        try:
            mesh = Mesh(Box(tuple(data["center"]), data["radius"]), data["n"])
            arcs = {k: tuple(ArcBatch.checked(ArcBatch(**{f: np.array(b[f]) for f in FIELDS}), len(pts), p)
                             for p, b in enumerate(data[k]))
                    for k, pts in (("nodes", mesh.nodes), ("check", mesh.check))}
            primitives = tuple(data["primitives"])
        except (KeyError, TypeError, ValueError, DriftlessError) as exc:
            raise ConfigError(f"mesh values: invalid data ({exc})") from None
        if not len(primitives) == len(arcs["nodes"]) == len(arcs["check"]):
            raise ConfigError("mesh values: primitives, nodes and check disagree in length")
        return cls(mesh, primitives, arcs["nodes"], arcs["check"])


def sample_mesh(waf: ArcMap, mesh: Mesh, primitives: tuple[str, ...], progress: bool = True,
                engine=None) -> MeshValues:
    """Evaluate (17) at the nodes and check points of ``mesh`` for every primitive (one sweep).

    Args:
        waf: the exact map.
        mesh: the mesh.
        primitives: the primitives' names.
        progress: show a progress bar.
        engine: where the tasks run (``sweep.Engine``; default: this process).
    Returns:
        MeshValues.
    """
    n = len(mesh.nodes)
    both = evaluate_mesh(waf, tuple(primitives), np.vstack([mesh.nodes, mesh.check]), progress, engine)
    nodes = tuple(b.take(slice(None, n)) for b in both)
    check = tuple(b.take(slice(n, None)) for b in both)
    return MeshValues(mesh, tuple(primitives), nodes, check)
