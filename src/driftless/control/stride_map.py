"""The reduced stride map rho_p(z) of (15) with the stride outputs of (17), as one object per gait.

``StrideMap(model, gait)`` evaluates, from the pre-impact state z = (q1', theta') on S cap Z that
ends one stride, the next such state rho_p(z), the heading change dq1_p(z), and the CoM
displacement (dX_p, dY_p)(z) over the stride in the heading frame at its start (docs/architecture.md §4), with
l_p = |(dX, dY)| and s_p = atan2(dY, dX). Every evaluation is checked for feasibility (normal force,
friction cone, impact impulse, lift-off, swing-toe clearance, theta monotonic); a violation is a
GaitFailure naming what failed, never a number.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arc import ArcBatch
from ..errors import GaitFailure
from ..model.robot import BipedModel
from ..schema import check_choice
from .codegen import FastCall, compile_functions
from .gait import GaitParams
from .surface import Surface, build_surface, stride_displacement, to_heading_frame
from .zero_dynamics import DIAG_NAMES, METHODS, STAGES, stride_function
from ..artifacts import content_hash
from ..sweep import memo


@dataclass(frozen=True)
class Limits:
    """Feasibility limits checked on every step (docs/architecture.md §4)."""

    friction: float = 0.7  # mu_s, for stance forces and the impact impulse
    min_normal_force: float = 0.0  # N; > this along the whole step
    min_clearance: float = 0.0  # m; swing toe above this between lift-off and touchdown
    min_thetadot: float = 0.1  # rad/s; below it the robot stalls at mid-stance: a fall (the map is
    # singular there: yaw and time grow without bound as theta' -> 0)


@dataclass(frozen=True)
class StrideResult:
    z_next: np.ndarray
    dq1: float  # heading change over the stride (rad)
    dX: float  # CoM displacement in the heading frame at the start of the stride (m)
    dY: float
    duration: float  # s
    step_dq1: tuple[float, float]  # stance-yaw change of each step (model coordinates)
    step_times: tuple[float, float]
    metrics: dict = field(default_factory=dict)  # per step, DIAG_NAMES -> value, plus impact terms

    @property
    def l(self) -> float:
        return float(np.hypot(self.dX, self.dY))

    @property
    def s(self) -> float:
        return float(np.arctan2(self.dY, self.dX))


_COMPILED: dict = {}


def _compiled(model: BipedModel, degree: int, n1: int, n2: int, method: str = "rk4"):
    """The compiled stride function for this robot, Bezier degree, method and grid (cached)."""
    key = (model.params_hash, degree, n1, n2, method)
    if key not in _COMPILED:
        f = stride_function(model.chain, degree, n1, n2, method)
        name = f"zd_stride_{model.params_hash}_d{degree}_{n1}_{n2}" + ("" if method == "rk4" else f"_{method}")
        _COMPILED[key] = compile_functions(name, [f])["zd_stride"]
    return _COMPILED[key]


class StrideMap:
    """rho_p and the walking-arc function A_p of (17) for one gait primitive."""

    def __init__(self, model: BipedModel, gait: GaitParams, steps_per_step: int = 40,
                 limits: Limits | None = None, surface: Surface | None = None, method: str = "rk4"):
        check_choice("method", method, METHODS)
        self.model = model
        self.gait = gait
        self.limits = limits or Limits()
        self.surface: Surface = surface or build_surface(model, gait)
        n1 = max(2, int(round(steps_per_step * gait.corr_frac)))
        n2 = max(2, steps_per_step - n1)
        self.method, self.steps_per_step = method, steps_per_step
        self.evaluations = 2 * STAGES[method] * (n1 + n2)  # right-hand-side evaluations per stride
        self._f = FastCall(_compiled(model, gait.degree, n1, n2, method))
        s = self.surface
        th_c = s.theta_plus + gait.corr_frac * (s.theta_minus - s.theta_plus)
        self.G = np.concatenate([gait.alpha.ravel(order="F"), [s.theta_plus, s.theta_minus, th_c],
                                 s.qa_plus, s.D.ravel(order="F"), gait.hs_vector()])

    # --- raw evaluation ------------------------------------------------------------------------
    def _raw(self, z):
        zn, meta, diag = self._f(z, self.G)
        return zn.copy(), meta.copy(), diag.reshape(self._f.shapes[2], order="F")

    def rho(self, z) -> np.ndarray:
        """rho_p(z) of (15), without feasibility checks (for Jacobians and Newton)."""
        return self._raw(z)[0]

    def evaluate(self, z, check: bool = True) -> StrideResult:
        """One stride from pre-impact z: rho_p(z), dq1_p(z), (dX_p, dY_p)(z), with checks."""
        z = np.asarray(z, float)
        zn, meta, diag = self._raw(z)
        metrics = self._metrics((z, meta[4:6]), zn, diag)
        if check:
            self._check(metrics)
        dC, dq1, heading = stride_displacement(self.surface, 0.0, meta[0], meta[1])
        dX, dY = to_heading_frame(dC, heading)
        return StrideResult(zn, float(dq1), float(dX), float(dY), float(meta[2] + meta[3]),
                            (float(meta[0]), float(meta[1])), (float(meta[2]), float(meta[3])), metrics)

    def _metrics(self, z_pre, zn, diag) -> dict:
        """Per-step diagnostics; ``z_pre`` holds the pre-impact state before each step's impact."""
        out = {}
        s = self.surface
        for k, name in enumerate(("left", "right")):
            d = {n: float(diag[i, k]) for i, n in enumerate(DIAG_NAMES)}
            zin = z_pre[k]
            F = s.impulse_map @ zin
            v = s.liftoff_map @ zin
            d["impact_normal_impulse"] = float(F[2])
            d["impact_friction_ratio"] = float(np.hypot(F[0], F[1]) / F[2]) if F[2] > 0 else np.inf
            d["liftoff_velocity"] = float(v[2])
            d["finite"] = bool(np.all(np.isfinite(diag[:, k])) and np.all(np.isfinite(zn)))
            out[name] = d
        return out

    def _check(self, metrics: dict):
        lim = self.limits
        for k, name in enumerate(("left", "right")):
            d = metrics[name]
            if not d["finite"] or d["min_thetadot"] <= lim.min_thetadot:
                raise GaitFailure("theta_monotonic", f"{name} step: theta nearly stops increasing "
                                  f"(min theta' = {d['min_thetadot']:.3g} rad/s <= {lim.min_thetadot})",
                                  step=k)
            if d["impact_normal_impulse"] <= 0:
                raise GaitFailure("impact_friction", f"{name} step: impact impulse pulls the toe "
                                  f"down ({d['impact_normal_impulse']:.3g} N s)", step=k)
            if d["impact_friction_ratio"] > lim.friction:
                raise GaitFailure("impact_friction", f"{name} step: impact impulse outside the friction"
                                  f" cone (ratio {d['impact_friction_ratio']:.3f} > {lim.friction})", step=k)
            if d["liftoff_velocity"] < -1e-9:
                raise GaitFailure("liftoff", f"{name} step: the old stance toe is pushed into the "
                                  f"ground (v_z = {d['liftoff_velocity']:.3g} m/s)", step=k)
            if d["min_normal_force"] <= lim.min_normal_force:
                raise GaitFailure("normal_force", f"{name} step: stance normal force "
                                  f"{d['min_normal_force']:.3g} N <= {lim.min_normal_force} N", step=k)
            if d["max_friction_ratio"] > lim.friction:
                raise GaitFailure("friction", f"{name} step: friction ratio "
                                  f"{d['max_friction_ratio']:.3f} > {lim.friction}", step=k)
            if d["min_clearance"] <= lim.min_clearance:
                raise GaitFailure("clearance", f"{name} step: swing toe at {d['min_clearance']:.3g} m,"
                                  f" not above {lim.min_clearance} m before touchdown", step=k)

    # --- derived quantities --------------------------------------------------------------------
    def __call__(self, z) -> StrideResult:
        return self.evaluate(z)

    def jacobian(self, z, h: float = 1e-6) -> np.ndarray:
        """d rho_p / dz by central differences on the (smooth, fixed-step) discrete map."""
        z = np.asarray(z, float)
        J = np.empty((2, 2))
        for i in range(2):
            e = np.zeros(2)
            e[i] = h * max(1.0, abs(z[i]))
            J[:, i] = (self.rho(z + e) - self.rho(z - e)) / (2 * e[i])
        return J

    def fixed_point(self, z0, tol: float = 1e-12, max_iter: int = 30) -> np.ndarray:
        """Newton's method on rho_p(z) - z = 0."""
        z = np.asarray(z0, float).copy()
        for _ in range(max_iter):
            r = self.rho(z) - z
            if not np.all(np.isfinite(r)):
                raise GaitFailure("integration", f"stride map undefined near z = {z}")
            if np.max(np.abs(r)) < tol:
                return z
            z = z - np.linalg.solve(self.jacobian(z) - np.eye(2), r)
        r = np.max(np.abs(self.rho(z) - z))
        if r < 1e3 * tol:
            return z
        raise GaitFailure("integration", f"no fixed point found from {np.asarray(z0)} (residual {r:.2e})")

    def batch(self, Z: np.ndarray) -> ArcBatch:
        """WAF (17) for many states; infeasible strides come back with ok = False."""
        Z = np.atleast_2d(np.asarray(Z, float))
        n = len(Z)
        zn, dq1, l, s = np.full((n, 2), np.nan), np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        ok = np.zeros(n, bool)
        for i, z in enumerate(Z):
            try:
                r = self.evaluate(z)
            except GaitFailure:
                continue
            zn[i], dq1[i], l[i], s[i], ok[i] = r.z_next, r.dq1, r.l, r.s, True
        return ArcBatch(zn, dq1, l, s, ok)


class StrideMaps:
    """The exact walking-arc map (17) of a set of gaits as a picklable ArcMap, ``(p, Z) -> ArcBatch``.

    It carries only plain parameters (robot, gaits, RK4 grid, limits), so it can be sent to Dask
    workers; the compiled stride maps are built on first use in each process (``sweep.memo``,
    the C library itself coming from the compiled-library cache) and never pickled.
    """

    def __init__(self, robot, gaits, steps_per_step: int = 40, limits: Limits | None = None,
                 maps: list[StrideMap] | None = None, method: str = "rk4"):
        """Args:
            robot: the RobotParams.
            gaits: the GaitParams of the primitives, in index order.
            steps_per_step: fixed steps per step of ``method``.
            limits: feasibility limits (default ``Limits()``).
            maps: already built StrideMaps of exactly these inputs (this process's, not pickled).
            method: the integrator ("rk4" or "rk8").
        """
        self.method = method
        self.robot, self.gaits = robot, tuple(gaits)
        self.steps_per_step, self.limits = steps_per_step, limits or Limits()
        self._maps = maps

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_maps"} | {"_maps": None}

    @property
    def maps(self) -> list[StrideMap]:
        """The StrideMaps, built once per process."""
        if self._maps is None:
            key = ("stride_maps", content_hash(self.robot.to_dict()), content_hash([g.to_dict() for g in self.gaits]),
                   self.steps_per_step, self.limits, self.method)

            def build():
                model = BipedModel(self.robot)
                return [StrideMap(model, g, self.steps_per_step, self.limits, method=self.method) for g in self.gaits]
            self._maps = memo(key, build)
        return self._maps

    def __call__(self, p: int, Z) -> ArcBatch:
        return self.maps[p].batch(Z)
