"""A walk of a plan on a walker under a policy, and its record (docs/architecture.md §9).

``run(plan, env, walker, policy, pushes)`` is the one loop: it places the walker at the plan's
root, asks the policy for each stride's primitive, walks it (with the push of that stride, if
any), records what the walker measured and tells the policy, until the policy is done or stops, or
the robot falls. The ``Execution`` it returns is everything a report or a viewer needs; viewers
render it and never simulate.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..control.gait import GaitParams
from ..errors import GaitFailure
from ..planning.environment import Environment
from ..planning.plan import Plan
from ..walk.outcome import StrideOutcome, WalkState
from ..walk.walker import Walker


class Policy(Protocol):
    """Chooses each stride's primitive from what the walker measured.

    After ``start``: ``choose`` gives stride k's primitive (None: stop, ``stop_reason`` says why,
    "" for a plan walked to its end); ``observe`` takes the stride's outcome and returns the CoM the
    followed plan predicted for its end; ``done`` turns True when the walk is over;
    ``final_target()`` is the last plan's final CoM. ``replans`` (replans made), ``found``
    ([(stride, Plan)] adopted), ``replan_s`` (their wall times) and ``repaired`` (how many were
    repairs) describe its replanning.
    """

    gaits: list[GaitParams]
    done: bool
    stop_reason: str
    replans: int
    found: list
    replan_s: list
    repaired: int

    def start(self, plan: Plan, env: Environment | None) -> None:
        """Begin following ``plan``."""

    def choose(self, k: int, state: WalkState) -> int | None:
        """Stride k's primitive from the walker's state, or None to stop."""

    def observe(self, k: int, primitive: int, outcome: StrideOutcome) -> np.ndarray:
        """Take stride k's outcome; the CoM (m) the followed plan predicted for its end."""

    def final_target(self) -> np.ndarray:
        """The last followed plan's final CoM (m)."""


@dataclass(frozen=True)
class Execution:
    """A walk's record.

    mode: what ran ("full", "reduced", "mujoco", "full+replan", ...); strides: strides completed;
    planned_xy: (k+1, 2) the first plan's CoM at stride starts; executed_xy: (m+1, 2) the executed
    CoM at stride starts (m <= k if it fell); path_xy: the executed CoM sampled within the strides
    (for the figure and collisions); drift_m: (m,) distance of each stride's end from the followed
    plan's prediction; collision, reached_goal, fell, failure: the outcome (a stop that is not a
    fall has ``failure`` set and ``fell`` False); z: (m+1, 2) the reduced state at stride starts;
    primitives: (m,) the primitive walked on each stride; replans: [(stride, Plan)] the plans
    adopted; replan_s: the wall time of each replan (s); replan_count: replans made; repaired: how
    many were repairs; final_error_m: distance of the final CoM from the last plan's final CoM (NaN
    after a fall); pushes: {stride: Push}; outcomes: the walker's StrideOutcomes (their samples are
    what viewers draw); path_t: the time of each path_xy sample (s); min_clearance_m: the least room
    the CoM kept from walls and obstacles, where they were when it passed, beyond the robot radius
    (m; < 0: a collision).
    """

    mode: str
    strides: int
    planned_xy: np.ndarray
    executed_xy: np.ndarray
    path_xy: np.ndarray
    drift_m: np.ndarray
    collision: bool
    reached_goal: bool
    fell: bool
    failure: str = ""
    z: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    primitives: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    replans: tuple = ()
    replan_s: tuple = ()
    replan_count: int = 0
    repaired: int = 0
    final_error_m: float = float("nan")
    pushes: dict = field(default_factory=dict)
    outcomes: tuple = field(default=(), repr=False)
    path_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    min_clearance_m: float = float("nan")

    @property
    def final_drift_m(self) -> float:
        """Drift after the last stride (m)."""
        return float(self.drift_m[-1]) if len(self.drift_m) else 0.0

    @property
    def max_drift_m(self) -> float:
        """The largest drift over the walk (m)."""
        return float(np.max(self.drift_m)) if len(self.drift_m) else 0.0

    def summary(self) -> dict:
        """The keys of ``driftless execute --json`` (a contract)."""
        return {"strides": self.strides, "final_drift_m": self.final_drift_m, "max_drift_m": self.max_drift_m,
                "collision": self.collision, "reached_goal": self.reached_goal, "fell": self.fell}

    def to_dict(self) -> dict:
        """The record of ``execute --out`` (without the samples)."""
        return self.summary() | {"mode": self.mode, "failure": self.failure,
                                 "planned_xy": self.planned_xy.tolist(), "executed_xy": self.executed_xy.tolist(),
                                 "path_xy": self.path_xy.tolist(), "drift_m": self.drift_m.tolist(),
                                 "z": self.z.tolist()}


def judge(env: Environment | None, path: np.ndarray, xy_end: np.ndarray, failure: str,
          path_t: np.ndarray | None = None) -> tuple[bool, bool, float]:
    """(collision, reached, min_clearance_m): the sampled CoM path leaves free space (not inflated
    by the sway), or comes within the robot radius of a mover where the mover is at that sample's
    time; the final CoM lies within gamma of the goal and the walk did not fail; the least room
    kept (``Environment.clearance_at``; NaN without times). Without an environment, neither."""
    if env is None:
        return False, False, float("nan")
    collision = bool(len(path) > 1 and not np.all(env.segments_free(path[:-1], path[1:])))
    room = float("nan")
    if path_t is not None and len(path_t) == len(path) and len(path):
        room = float(np.min(env.clearance_at(path, path_t)))
        collision = collision or (bool(env.movers) and room < 0)
    reached = bool(not failure and np.hypot(*(xy_end - np.array(env.goal))) <= env.tolerance)
    return collision, reached, room


def run(plan: Plan, env: Environment | None, walker: Walker, policy: Policy, pushes: dict | None = None,
        mode: str = "full") -> Execution:
    """Walk ``plan`` on ``walker`` under ``policy`` (module docstring).

    Args:
        plan: the (first) plan: its root pose and z start the walk.
        env: its Environment (collisions, goal), or None.
        walker: a ``walk.Walker``.
        policy: ``OpenLoop`` or ``ReplanningSupervisor``.
        pushes: {stride index: ``walk.Push``}, or None.
        mode: the Execution's mode.
    Returns:
        Execution (a fall ends it early, with ``fell`` and ``failure``).
    """
    pushes = pushes or {}
    policy.start(plan, env)
    prims = plan.primitives
    walker.reset(policy.gaits[int(prims[0]) if len(prims) else 0], plan.z[0], tuple(plan.poses[0]))
    xy, path, zs = [plan.poses[0, :2].copy()], [plan.poses[0, :2].copy()], [plan.z[0].copy()]
    predicted, walked, outcomes, failure, fell, times, t = [], [], [], "", False, [0.0], 0.0
    for k in itertools.count():
        if policy.done:
            break
        p = policy.choose(k, walker.state)
        if p is None:
            failure = policy.stop_reason
            break
        try:
            o = walker.stride(policy.gaits[p], pushes.get(k))
        except GaitFailure as exc:
            failure, fell = str(exc), True
            break
        walked.append(p)
        outcomes.append(o)
        path.extend(o.com_path[:, :2])
        times.extend(t + np.concatenate([np.asarray(r.t, float) for _, r in o.records]) if o.records else [])
        t += o.duration
        xy.append(o.com_end[:2].copy())
        zs.append(o.z_next)
        predicted.append(policy.observe(k, p, o))
    xy, path, times = np.array(xy), np.array(path), np.array(times)
    drift = np.linalg.norm(xy[1:] - np.array(predicted).reshape(-1, 2), axis=1)
    collision, reached, room = judge(env, path, xy[-1], failure, times if len(times) == len(path) else None)
    err = float("nan") if fell else float(np.linalg.norm(xy[-1] - policy.final_target()))
    return Execution(mode, len(drift), plan.poses[:, :2], xy, path, drift, collision, reached, fell, failure,
                     np.array(zs), np.array(walked, dtype=np.int64), tuple(policy.found), tuple(policy.replan_s),
                     policy.replans, policy.repaired, err, dict(pushes), tuple(outcomes), times, room)
