"""Building the AWAF (18): mesh B_R(z_bar) (19), evaluate (17) at the nodes, fit polynomials.

Section V-A: z_bar is the centroid of the fixed points, R = 0.05, 400 nodes, and rho_p, dq1_p, l_p,
s_p are fitted with polynomials of degrees 3, 6, 3 and 5 (the two components of rho_p share a degree):
``PAPER_FIT``. Our default is Chebyshev, degrees (8, 12, 10, 12), with R from the certificate.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..schema import Section, bounded
from ..errors import ConfigError, DriftlessError
from .actions import AWAF, FUNCTIONS, default_primitives
from .box import Box
from ..arc import ArcBatch, ArcMap
from .mesh import Mesh, MeshValues, sample_mesh
from .polyfit import BASES, MAX_DEGREE, design_matrix, fit_poly, n_terms


@dataclass(frozen=True)
class FitConfig(Section):
    """AWAF fit settings (Section IV-C, V-A).

    mesh_n: nodes per axis of the mesh on B_R (19) (the paper: 20, so 400 nodes).
    R: the least half-width of B_R (rad/s); ``build_awaf`` uses the larger of it and the
        certificate's R (the box must hold M-bar).
    basis: "chebyshev" or "monomial" ("monomial" with degrees (3, 6, 3, 5) is the paper's mode).
    degrees: total degrees of the fits of (rho_p, dq1_p, l_p, s_p).
    infeasible: mesh nodes where the robot falls: "drop" them from the fit, or "error".
    """

    mesh_n: int = bounded(20, 2, 200)
    R: float = bounded(0.05, 0.0, 1.0, lo_open=True)
    basis: str = "chebyshev"
    degrees: tuple[int, int, int, int] = bounded((8, 12, 10, 12), 0, MAX_DEGREE)
    infeasible: str = "drop"

    def check(self, prefix: str = ""):
        """The basis and the policy are known, and the mesh determines every coefficient.

        Args:
            prefix: prepended to field names in messages.
        """
        def bad(name, expected):
            value = getattr(self, name)
            return ConfigError(f"{prefix}{name}: expected {expected}, got {value!r}", prefix + name, value)

        if self.basis not in BASES:
            raise bad("basis", f"one of {BASES}")
        if n_terms(max(self.degrees)) > self.mesh_n ** 2:
            raise bad("degrees", f"degrees whose {n_terms(max(self.degrees))} coefficients a "
                      f"{self.mesh_n}x{self.mesh_n} mesh can determine")
        if self.infeasible not in ("drop", "error"):
            raise bad("infeasible", "'drop' or 'error'")


NODES_PER_COEFFICIENT = 1.5  # least mesh nodes per fitted coefficient when the fit is restricted to M-bar

PAPER_FIT = FitConfig(basis="monomial", degrees=(3, 6, 3, 5))  # the paper's degrees, Section V-A


def fit_awaf(mesh_values: MeshValues, config: FitConfig = FitConfig()) -> AWAF:
    """Least-squares AWAF (18) from the exact values (17) at the mesh nodes, with the held-out
    residuals at the check points in each fit.

    Where the robot falls at a node (a corner of B_R can lie outside the map's domain while the
    trapping set M-bar of Theorem 1 does not), ``config.infeasible == "drop"`` leaves the node out of
    the fit; ``"error"`` raises DriftlessError. The caller checks that M-bar lies where the map is
    defined (``Pipeline.awaf``)."""
    config.validate()
    mesh = mesh_values.mesh
    degree = dict(zip(FUNCTIONS, (config.degrees[0], *config.degrees)))
    fits = []
    for name, nodes, check in zip(mesh_values.primitives, mesh_values.nodes, mesh_values.check):
        if config.infeasible == "error":
            _require_ok(name, nodes, mesh.nodes, "nodes", mesh.box)
            _require_ok(name, check, mesh.check, "check points", mesh.box)
        a, b = nodes.ok, check.ok
        fits.append(tuple(fit_poly(mesh.nodes[a], _values(nodes, fn)[a], basis=config.basis, degree=degree[fn],
                                   box=mesh.box, Z_check=mesh.check[b], y_check=_values(check, fn)[b])
                          for fn in FUNCTIONS))
    return AWAF(mesh_values.primitives, tuple(fits))


def _require_ok(name: str, arc, points: np.ndarray, where: str, box: Box):
    if not arc.ok.all():
        z = points[np.flatnonzero(~arc.ok)[0]]
        raise DriftlessError(f"{name}: the exact map fails at {np.sum(~arc.ok)} mesh {where}, first at "
                             f"z = ({z[0]:.6g}, {z[1]:.6g}); shrink R (now {box.radius:.6g})")


def _values(arc, fn: str) -> np.ndarray:
    if fn == "rho1":
        return arc.z_next[:, 0]
    if fn == "rho2":
        return arc.z_next[:, 1]
    return getattr(arc, fn)


@dataclass(frozen=True, eq=False)
class AwafBuild:
    """The AWAF artifact: the fits and what the mesh found.

    awaf: the fitted AWAF (18); falls_at_nodes: per primitive, mesh nodes of B_R where the robot
    falls; nodes_in_fit: per primitive, nodes used by the fits; mesh_nodes: nodes of the mesh.
    """

    awaf: AWAF
    falls_at_nodes: dict
    nodes_in_fit: dict
    mesh_nodes: int

    def to_dict(self) -> dict:
        """JSON-friendly form (the cached ``awaf`` artifact's payload).

        Returns:
            dict with keys awaf, falls_at_nodes, nodes_in_fit, mesh_nodes.
        """
        return {"awaf": self.awaf.to_dict(), "falls_at_nodes": dict(self.falls_at_nodes),
                "nodes_in_fit": dict(self.nodes_in_fit), "mesh_nodes": int(self.mesh_nodes)}

    @classmethod
    def from_dict(cls, data: dict) -> "AwafBuild":
        """Inverse of ``to_dict``.

        Args:
            data: the dict.
        Returns:
            AwafBuild.
        Raises:
            ConfigError: malformed data.
        """
        try:
            return cls(AWAF.from_dict(data["awaf"]), dict(data["falls_at_nodes"]), dict(data["nodes_in_fit"]),
                       int(data["mesh_nodes"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"awaf artifact: malformed ({exc!r})") from None


def near_trapping_set(certificate, Z: np.ndarray, spacing: float, reach: int = 1) -> np.ndarray:
    """Points within ``reach`` mesh spacings of M-bar(kappa) (in the grid's steps along each axis):
    Theorem 1 confines the reduced state to M-bar, so the fits need (and get) accuracy there
    (Section IV-C).

    Args:
        certificate: a ``Certificate`` (its ``in_Mbar``).
        Z: (n, 2) states (rad/s).
        spacing: the mesh spacing (rad/s).
        reach: how many spacings (>= 1).
    Returns:
        (n,) bool.
    """
    steps = range(-reach, reach + 1)
    offs = spacing * np.array([[a, b] for a in steps for b in steps])
    return np.any([certificate.in_Mbar(Z + o) for o in offs], axis=0)


def check_trapping_set_feasible(waf: ArcMap, certificate, primitives: tuple[str, ...], n: int = 90):
    """The trapping set M-bar(kappa) must lie where every rho_p is defined (the mesh may drop
    nodes of B_R outside it, never inside).

    Args:
        waf: the exact map (17).
        certificate: the ``Certificate``.
        primitives: the primitives' names.
        n: boundary points per ellipse M_p.
    Raises:
        DriftlessError: naming the primitive and the state where the robot falls.
    """
    pts = [certificate.boundary(p, "M", n) for p in range(len(certificate.primitives))]
    Z = np.vstack(pts + [np.array(certificate.z_stars)])
    for p, name in enumerate(primitives):
        ok = ArcBatch.checked(waf(p, Z), len(Z), p).ok
        if not ok.all():
            z = Z[np.flatnonzero(~ok)[0]]
            raise DriftlessError(f"{name}: the robot falls at z = ({z[0]:.5g}, {z[1]:.5g}) inside the "
                                 f"trapping set M-bar(kappa = {certificate.kappa:g}); choose a smaller kappa")


def _enough_nodes(mesh: Mesh, keep: np.ndarray, ok: np.ndarray, config: FitConfig) -> bool:
    """The kept nodes determine the highest-degree fit: NODES_PER_COEFFICIENT x its coefficients
    and a design matrix of full rank (or every node where the robot stands is kept already)."""
    if np.sum(keep) == np.sum(ok):
        return True
    d = max(config.degrees)
    if np.sum(keep) < NODES_PER_COEFFICIENT * n_terms(d):
        return False
    u1, u2, _ = mesh.box.scale(mesh.nodes[keep])
    return int(np.linalg.matrix_rank(design_matrix(config.basis, d, u1, u2))) == n_terms(d)


def build_awaf(waf: ArcMap, fixed_points, config: FitConfig = FitConfig(), R: float | None = None,
               primitives: tuple[str, ...] | None = None, progress: bool = True,
               certificate=None, engine=None) -> AwafBuild:
    """The whole Section IV-C recipe: z_bar = centroid of the fixed points, the box B_R(z_bar) (19),
    the mesh, the exact values (17) and the fits (18).

    With a ``certificate`` (the shipped recipe), R is at least the certificate's, M-bar(kappa) must
    lie where every map is defined, and the fits use the nodes within one mesh spacing of M-bar.

    Args:
        waf: the exact map (17), (p, Z) -> ArcBatch.
        fixed_points: z*_p, (P, 2) (rad/s).
        config: the fit settings.
        R: half-width of B_R (rad/s); default config.R, raised to the certificate's R if given.
        primitives: the primitives' names (default R1, R2, ...).
        progress: progress bars while the mesh is evaluated.
        certificate: a ``Certificate`` of Theorem 1, or None.
        engine: where the mesh's tasks run (``sweep.Engine``; default: this process).
    Returns:
        AwafBuild.
    Raises:
        ConfigError: a fixed point outside B_R, or a mesh too large for the memory.
        DriftlessError: the robot falls inside M-bar, or at a node when config.infeasible = "error".
    """
    config.validate()
    zs = np.asarray(fixed_points, dtype=float).reshape(-1, 2)
    radius = config.R if R is None else R
    if certificate is not None:
        radius = max(radius, certificate.R)
    box = Box(tuple(zs.mean(axis=0)), radius)
    if not box.contains(zs).all():
        raise ConfigError(f"R = {box.radius:.6g}: the box B_R around the centroid does not contain every "
                          f"fixed point {zs.tolist()}", "R", box.radius)
    primitives = default_primitives(len(zs)) if primitives is None else tuple(primitives)
    if certificate is not None:
        check_trapping_set_feasible(waf, certificate, primitives)
    mesh = Mesh(box, config.mesh_n)
    values = sample_mesh(waf, mesh, primitives, progress, engine)
    falls = {n: int(np.sum(~v.ok)) for n, v in zip(primitives, values.nodes)}
    if config.infeasible == "error" and any(falls.values()):
        raise DriftlessError(f"the robot falls at mesh nodes of B_R (per primitive: {falls}); shrink "
                             "R or set [fit] infeasible = \"drop\"")
    if certificate is not None:
        # the nodes within k mesh spacings of M-bar, k = 1, 2, ... until every primitive's nodes
        # determine the highest-degree fit (a small M-bar on a coarse mesh would otherwise leave the
        # least-squares problem short of nodes, or rank deficient)
        h = 2 * box.radius / (mesh.n - 1)
        for k in range(1, mesh.n):
            keep_n = near_trapping_set(certificate, mesh.nodes, h, k)
            if all(_enough_nodes(mesh, v.ok & keep_n, v.ok, config) for v in values.nodes):
                break
        keep_c = near_trapping_set(certificate, mesh.check, h, k)
        values = dataclasses.replace(values, nodes=tuple(v.mask(keep_n) for v in values.nodes),
                                     check=tuple(v.mask(keep_c) for v in values.check))
    awaf = fit_awaf(values, config)
    return AwafBuild(awaf, falls, {n: int(np.sum(v.ok)) for n, v in zip(primitives, values.nodes)},
                     config.mesh_n ** 2)
