"""The gait NLP's terms: every cost and constraint is one named object with its function and its
scale (as TOWR names its constraints and Crocoddyl adds named costs), so the problem is the list
of its terms, with no list of names kept beside a list of values.

A term reads an ``Orbit``: one primitive's stride at its fixed point (the step metrics of the
reduced map, its spectral radius and turn), or, for the terms of the whole library, all of them.
Scales and margins are ``[gaits]`` settings (``GaitOptConfig``): a constraint's value is
``scale * g`` with g >= 0 feasible; a cost's is ``weight * (value / scale)^2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Orbit:
    """A primitive's stride at its fixed point, as the terms read it.

    left, right: the reduced map's metrics of the two steps; rho: the stride map's spectral
    radius; turn_deg: the heading change (deg); target_deg: the primitive's target; mg: the
    robot's weight (N); corners: the metrics at the corners of z* +- the domain margin (a list of
    metric dicts); half_stride_m: half the stride's length (m); z: the fixed point (rad/s).
    """

    left: dict
    right: dict
    rho: float
    turn_deg: float
    target_deg: float
    mg: float
    corners: list
    half_stride_m: float
    z: np.ndarray

    def least(self, key: str) -> float:
        """The smaller of the two steps' ``key``."""
        return min(self.left[key], self.right[key])

    def most(self, key: str) -> float:
        """The larger of the two steps' ``key``."""
        return max(self.left[key], self.right[key])


@dataclass(frozen=True)
class Constraint:
    """g(orbit, cfg) >= 0, named; its value is g times the ``[gaits]`` setting ``scale`` (None: 1)."""

    name: str
    g: Callable
    scale: str | None = None

    def value(self, x, cfg) -> float:
        """The scaled value at ``x`` (an Orbit, or the list of them for a library term)."""
        v = self.g(x, cfg)
        return v if self.scale is None else v * getattr(cfg, self.scale)


@dataclass(frozen=True)
class Cost:
    """weight * (f(orbit, cfg) / scale)^2 averaged over its entries, named; ``weight`` and
    ``scale`` name ``[gaits]`` settings (weight None: 1)."""

    name: str
    f: Callable
    scale: str
    weight: str | None = None

    def value(self, o: Orbit, cfg) -> float:
        """The weighted, scaled cost of one primitive."""
        v = float(np.mean((np.asarray(self.f(o, cfg)) / getattr(cfg, self.scale)) ** 2))
        return v if self.weight is None else getattr(cfg, self.weight) * v


def _peaks(o: Orbit, cfg) -> np.ndarray:
    return np.array([max(o.left[f"u{i}"], o.right[f"u{i}"]) for i in range(3, 10)])


def _corners(o: Orbit, pick, *keys, finite_or=None):
    """The least (pick min) or largest (max) of ``keys`` over the corners' steps, from +-inf, in
    order (a step that fell counts as ``finite_or`` when given)."""
    vals = [np.inf if pick is min else -np.inf]
    for c in o.corners:
        for m in c.values():
            vals += [m[k] if finite_or is None or m["finite"] else finite_or for k in keys]
    return pick(vals)


COSTS = (
    Cost("peak_torque", _peaks, "torque_scale_nm"),
    Cost("cop_offset", lambda o, c: o.most("max_cop_offset"), "cop_scale_m", "cop_weight"),
    Cost("turn_error", lambda o, c: o.turn_deg - o.target_deg, "turn_scale_deg", "turn_weight"),
)

CONSTRAINTS = (
    Constraint("spectral_radius", lambda o, c: c.max_spectral_radius - o.rho),
    Constraint("normal_force", lambda o, c: o.least("min_normal_force") / o.mg - c.min_normal_force_frac),
    Constraint("friction", lambda o, c: c.max_friction - o.most("max_friction_ratio")),
    Constraint("impact_friction", lambda o, c: c.max_friction - o.most("impact_friction_ratio")),
    Constraint("clearance", lambda o, c: o.least("min_clearance"), "clearance_scale"),
    Constraint("stance_knee", lambda o, c: o.least("min_stance_knee") - c.min_knee_rad),
    Constraint("swing_knee", lambda o, c: -c.min_knee_rad - o.most("max_swing_knee")),
    Constraint("toe_distance", lambda o, c: o.least("min_toe_distance") - c.min_toe_distance_m),
    Constraint("liftoff", lambda o, c: o.least("liftoff_velocity")),
    Constraint("min_thetadot", lambda o, c: o.least("min_thetadot") - c.min_thetadot),
    Constraint("cop", lambda o, c: c.max_cop_m - o.most("max_cop_offset")),
    Constraint("torque", lambda o, c: 1.0 - float(np.max(_peaks(o, c))) / c.max_torque_nm),
    # feasibility at the corners of z* +- domain_margin (a gait whose map is defined only at its
    # fixed point leaves no room for the certificate and the AWAF mesh)
    Constraint("margin_thetadot", lambda o, c: _corners(o, min, "min_thetadot", finite_or=-1.0)
               - c.margin_min_thetadot),
    Constraint("margin_normal_force", lambda o, c: _corners(o, min, "min_normal_force") / o.mg
               - c.margin_min_normal_force_frac),
    Constraint("margin_friction", lambda o, c: c.max_friction + c.margin_friction_slack
               - _corners(o, max, "max_friction_ratio", "impact_friction_ratio")),
)


def _spread(orbits) -> float:
    return max(np.linalg.norm(a.z - b.z) for a in orbits for b in orbits)


LIBRARY_CONSTRAINTS = (  # on the whole library: its first primitive's step length, all fixed points
    Constraint("step_length_max", lambda os, c: c.step_length_tol_m - (os[0].half_stride_m - c.step_length_m)),
    Constraint("step_length_min", lambda os, c: c.step_length_tol_m + (os[0].half_stride_m - c.step_length_m)),
    Constraint("fixed_point_spread", lambda os, c: c.max_fixed_point_spread - _spread(os), "spread_scale"),
)


def constraint_names(names) -> list[str]:
    """The names of every constraint value, in order, for a library of primitives ``names``."""
    return [f"{n}:{c.name}" for n in names for c in CONSTRAINTS] + [c.name for c in LIBRARY_CONSTRAINTS]


def evaluate_terms(orbits: list[Orbit], cfg) -> tuple[float, list[float]]:
    """The NLP's cost (the mean over primitives of their costs) and its constraint values.

    Args:
        orbits: one Orbit per primitive, in the library's order.
        cfg: the ``GaitOptConfig`` (limits, scales, weights).
    Returns:
        (cost, constraints in the order of ``constraint_names``).
    """
    n = len(orbits)
    cost, cons = 0.0, []
    for o in orbits:
        terms = [c.value(o, cfg) for c in COSTS]
        cost += sum(terms[1:], terms[0]) / n
        cons += [c.value(o, cfg) for c in CONSTRAINTS]
    return cost, cons + [c.value(orbits, cfg) for c in LIBRARY_CONSTRAINTS]
