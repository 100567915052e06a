"""Executing a plan on the robot's dynamics (paper Section V-B, Fig. 5; DESIGN §6).

The plan's primitive sequence is run from the plan's initial state (pose of its root node, z = z*_1)
on the full-order closed loop (or, with ``mode="reduced"``, on the exact reduced map), and the CoM
at the end of every stride is compared with the plan's prediction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arcs.base import advance
from ..errors import GaitFailure


@dataclass(frozen=True)
class Execution:
    mode: str
    strides: int  # strides completed
    planned_xy: np.ndarray  # (k+1, 2) plan's CoM at stride starts
    executed_xy: np.ndarray  # (m+1, 2) executed CoM at stride starts (m <= k if it fell)
    path_xy: np.ndarray  # executed CoM sampled within the strides (for the figure and collisions)
    drift_m: np.ndarray  # (m,) distance planned vs executed after each stride
    collision: bool
    reached_goal: bool
    fell: bool
    failure: str = ""
    z: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def final_drift_m(self) -> float:
        return float(self.drift_m[-1]) if len(self.drift_m) else 0.0

    @property
    def max_drift_m(self) -> float:
        return float(np.max(self.drift_m)) if len(self.drift_m) else 0.0

    def summary(self) -> dict:
        """The keys of ``driftless execute --json`` (a contract)."""
        return {"strides": self.strides, "final_drift_m": self.final_drift_m, "max_drift_m": self.max_drift_m,
                "collision": self.collision, "reached_goal": self.reached_goal, "fell": self.fell}

    def to_dict(self) -> dict:
        return self.summary() | {"mode": self.mode, "failure": self.failure,
                                 "planned_xy": self.planned_xy.tolist(), "executed_xy": self.executed_xy.tolist(),
                                 "path_xy": self.path_xy.tolist(), "drift_m": self.drift_m.tolist(),
                                 "z": self.z.tolist()}


def replay_full(pipe, plan, samples_per_phase: int, max_strides: int | None = None):
    """Run the plan's primitives from its initial state on the full-order model: yields
    (stride index, primitive, StrideOutcome) and stops at the end or raises GaitFailure at a fall."""
    from ..control.full_order import FullOrderModel
    ec = pipe.cfg.execute
    fo = FullOrderModel(pipe.model, ec.kp, ec.kd, ec.friction, ec.rtol, ec.atol, samples_per_phase)
    gaits = pipe.library.gaits
    prims = [int(p) for p in plan.primitives][:max_strides]
    state = fo.initial_state(gaits[prims[0] if prims else 0], plan.z[0], tuple(plan.poses[0]))
    for k, p in enumerate(prims):
        o = fo.stride(gaits[p], state)
        yield k, p, o
        state = o.state


def _full(pipe, plan):
    xy = [plan.poses[0, :2].copy()]
    path = [plan.poses[0, :2].copy()]
    zs = [plan.z[0].copy()]
    failure = ""
    try:
        for _, _, o in replay_full(pipe, plan, pipe.cfg.execute.samples_per_phase):
            for frame, rec in o.records:
                for q in rec.q:
                    path.append(frame.point(pipe.model.com(q))[:2])
            xy.append(o.com_end[:2])
            zs.append(o.z_next)
    except GaitFailure as exc:
        failure = str(exc)
    return np.array(xy), np.array(path), np.array(zs), failure


def _reduced(pipe, plan):
    pose = plan.poses[0].copy()
    z = plan.z[0].copy()
    xy, zs, failure = [pose[:2].copy()], [z.copy()], ""
    for k, p in enumerate(plan.primitives):
        arc = pipe.exact(int(p), z[None, :])
        if not arc.ok[0]:
            failure = f"stride {k}: the robot falls (reduced map infeasible at z = {z.tolist()})"
            break
        pose = advance(pose, arc)[0]
        z = arc.z_next[0]
        xy.append(pose[:2].copy())
        zs.append(z.copy())
    return np.array(xy), np.array(xy), np.array(zs), failure


def execute_plan(pipe, plan, env=None, mode: str = "full") -> Execution:
    if mode not in ("full", "reduced"):
        raise ValueError("mode must be 'full' or 'reduced'")
    xy, path, zs, failure = (_full if mode == "full" else _reduced)(pipe, plan)
    planned = plan.poses[:, :2]
    m = len(xy) - 1
    drift = np.linalg.norm(xy[1:] - planned[1:m + 1], axis=1)
    collision = reached = False
    if env is not None:
        collision = not bool(np.all(env.segments_free(path[:-1], path[1:]))) if len(path) > 1 else False
        reached = bool(np.hypot(*(xy[-1] - np.array(env.goal))) <= env.tolerance) and not failure
    return Execution(mode, m, planned, xy, path, drift, collision, reached, bool(failure), failure, zs)
