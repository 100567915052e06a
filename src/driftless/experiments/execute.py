"""Executing a plan on the robot's dynamics (paper Section V-B, Fig. 5; docs/architecture.md §6).

The plan's primitive sequence is run from the plan's initial state (pose of its root node, z = z*_1)
on the full-order closed loop (or, with ``mode="reduced"``, on the exact reduced map), and the CoM
at the end of every stride is compared with the plan's prediction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arc import ArcMap, advance
from ..control.full_order import FullOrderModel, replay_full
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


def execute_full(plan, env, fo: FullOrderModel, gaits, pushes=None) -> Execution:
    """Run a plan on the full-order closed loop and compare with its prediction (Fig. 5).

    Args:
        plan: the Plan.
        env: its Environment (collision and goal checks), or None.
        fo: the full-order closed loop (``FullOrderModel.from_config``; its plant may differ from
            the controller's model).
        gaits: the library's gaits, indexed by primitive.
        pushes: {stride index: ``control.full_order.Push``}, or None.
    Returns:
        Execution (a fall ends it early, with ``fell`` and ``failure``).
    """
    xy, path, zs = [plan.poses[0, :2].copy()], [plan.poses[0, :2].copy()], [plan.z[0].copy()]
    failure = ""
    try:
        for _, _, o in replay_full(fo, gaits, plan.primitives, plan.z[0], plan.poses[0], pushes):
            path.extend(o.com_path(fo.model)[:, :2])
            xy.append(o.com_end[:2])
            zs.append(o.z_next)
    except GaitFailure as exc:
        failure = str(exc)
    return _compare("full", plan, env, np.array(xy), np.array(path), np.array(zs), failure)


def execute_reduced(plan, env, waf: ArcMap) -> Execution:
    """Run a plan on the exact reduced map (17) and compare with its prediction.

    Args:
        plan: the Plan.
        env: its Environment, or None.
        waf: the exact map, (p, Z) -> ArcBatch.
    Returns:
        Execution.
    """
    pose = plan.poses[0].copy()
    z = plan.z[0].copy()
    xy, zs, failure = [pose[:2].copy()], [z.copy()], ""
    for k, p in enumerate(plan.primitives):
        arc = waf(int(p), z[None, :])
        if not arc.ok[0]:
            failure = f"stride {k}: the robot falls (reduced map infeasible at z = {z.tolist()})"
            break
        pose = advance(pose, arc)[0]
        z = arc.z_next[0]
        xy.append(pose[:2].copy())
        zs.append(z.copy())
    return _compare("reduced", plan, env, np.array(xy), np.array(xy), np.array(zs), failure)


def _compare(mode, plan, env, xy, path, zs, failure) -> Execution:
    planned = plan.poses[:, :2]
    m = len(xy) - 1
    drift = np.linalg.norm(xy[1:] - planned[1:m + 1], axis=1)
    collision = reached = False
    if env is not None:
        collision = not bool(np.all(env.segments_free(path[:-1], path[1:]))) if len(path) > 1 else False
        reached = bool(np.hypot(*(xy[-1] - np.array(env.goal))) <= env.tolerance) and not failure
    return Execution(mode, m, planned, xy, path, drift, collision, reached, bool(failure), failure, zs)
