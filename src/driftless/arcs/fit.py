"""Building the AWAF (18): mesh B_R(z_bar) (19), evaluate (17) at the nodes, fit polynomials.

Section V-A: z_bar is the centroid of the fixed points, R = 0.05, 400 nodes, and rho_p, dq1_p, l_p,
s_p are fitted with polynomials of degrees 3, 6, 3 and 5 (the two components of rho_p share a degree):
``PAPER_FIT``. Our default is Chebyshev, degrees (8, 12, 10, 12), with R from the certificate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import dataclass_dict, load_dataclass
from ..errors import ConfigError, DriftlessError
from .actions import AWAF, FUNCTIONS, default_primitives
from .box import Box
from .mesh import ExactMap, Mesh, MeshValues, sample_mesh
from .polyfit import BASES, MAX_DEGREE, fit_poly, n_terms


@dataclass(frozen=True)
class FitConfig:
    """AWAF fit settings. ``degrees`` = (rho_p, dq1_p, l_p, s_p); ``R`` is the least half-width of
    B_R (19): the pipeline uses the larger of it and the certificate's R (the box must hold M-bar);
    ``workers`` > 1 evaluates the mesh in processes when the exact map can be pickled."""

    mesh_n: int = 20
    R: float = 0.05
    basis: str = "chebyshev"  # "monomial" with degrees (3, 6, 3, 5) is the paper's mode
    degrees: tuple[int, int, int, int] = (8, 12, 10, 12)
    workers: int = 1
    infeasible: str = "drop"  # mesh nodes where the robot falls: "drop" them from the fit, or "error"

    def validate(self, prefix: str = ""):
        def bad(name, expected):
            value = getattr(self, name)
            return ConfigError(f"{prefix}{name}: expected {expected}, got {value!r}", prefix + name, value)

        def is_int(v):
            return isinstance(v, int) and not isinstance(v, bool)

        if not is_int(self.mesh_n) or self.mesh_n < 2:
            raise bad("mesh_n", "an integer >= 2")
        if isinstance(self.R, bool) or not isinstance(self.R, (int, float)) or not (math.isfinite(self.R)
                                                                                   and self.R > 0):
            raise bad("R", "a positive number")
        if self.basis not in BASES:
            raise bad("basis", f"one of {BASES}")
        if not (isinstance(self.degrees, (tuple, list)) and len(self.degrees) == 4
                and all(is_int(d) and 0 <= d <= MAX_DEGREE for d in self.degrees)):
            raise bad("degrees", f"4 integers in [0, {MAX_DEGREE}] (rho, dq1, l, s)")
        if n_terms(max(self.degrees)) > self.mesh_n ** 2:
            raise bad("degrees", f"degrees whose {n_terms(max(self.degrees))} coefficients a "
                      f"{self.mesh_n}x{self.mesh_n} mesh can determine")
        if not is_int(self.workers) or self.workers < 1:
            raise bad("workers", "an integer >= 1")
        if self.infeasible not in ("drop", "error"):
            raise bad("infeasible", "'drop' or 'error'")

    def to_dict(self) -> dict:
        return dataclass_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "FitConfig":
        return load_dataclass(cls, data)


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


def build_awaf(exact: ExactMap, fixed_points, config: FitConfig = FitConfig(), R: float | None = None,
               primitives: tuple[str, ...] | None = None, progress: bool = True) -> AWAF:
    """The whole Section IV-C recipe: z_bar = centroid of the fixed points, B_R(z_bar) with
    R = ``R`` (e.g. the certificate's) or ``config.R``, mesh, exact values (17), fits (18).

    ConfigError if a fixed point lies outside B_R.
    """
    config.validate()
    zs = np.asarray(fixed_points, dtype=float).reshape(-1, 2)
    box = Box(tuple(zs.mean(axis=0)), config.R if R is None else R)
    if not box.contains(zs).all():
        raise ConfigError(f"R = {box.radius:.6g}: the box B_R around the centroid does not contain every "
                          f"fixed point {zs.tolist()}", "R", box.radius)
    primitives = default_primitives(len(zs)) if primitives is None else tuple(primitives)
    values = sample_mesh(exact, Mesh(box, config.mesh_n), primitives, progress, config.workers)
    return fit_awaf(values, config)
