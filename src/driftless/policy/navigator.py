"""The receding-horizon navigator: among moving obstacles, plan H strides from the measured state
at every stride, walk the first, and plan again (docs/architecture.md §10).

At each stride it predicts the movers from what it senses (``planning.spacetime.predict``) and
searches the cheapest free sequence (``planning.horizon.horizon_plan``) from the measured pose, z
(brought into B_R, where the fits hold) and time. The dwell N_d of Theorem 1 holds across the
plans: each search is rooted at the primitive being walked and its run, so no executed switch comes
before N_d strides on a primitive, and the switched system's trapping region still holds the state.
A stride lasts the primitive's orbit's stride time in the prediction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..arcs.actions import AWAF
from ..control.gait import GaitParams
from ..planning.cost_to_go import CostToGo, cost_to_go
from ..planning.environment import Environment
from ..planning.horizon import HorizonConfig, HorizonPlan, horizon_plan
from ..planning.plan import Plan
from ..planning.spacetime import predict
from ..walk.outcome import StrideOutcome, WalkState
from .recovery import into_box


@dataclass(frozen=True)
class Navigation:
    """What the navigator plans with: AWAF, the sway margin (m), each primitive's stride time (s),
    the certificate's dwell, the ``[horizon]`` settings, and what the robot senses (``[planner]
    sensing``, ``sensing_range_m``)."""

    awaf: AWAF
    sway_m: float
    durations: tuple[float, ...]
    dwell: int
    config: HorizonConfig
    sensing: str = "full"
    sensing_range_m: float = 5.0
    mode_suffix = "+horizon"  # of an Execution's mode ("full+horizon", "mujoco+horizon")

    def policy(self, gaits) -> "RecedingHorizon":
        """The navigator over ``gaits``."""
        return RecedingHorizon(gaits, self)

    def longest(self, plan: Plan) -> int:
        """The most strides a walk from ``plan``'s root may take (``[horizon] max_strides``)."""
        return self.config.max_strides


def root_plan(env: Environment, z0) -> Plan:
    """The 0-stride plan at ``env``'s start with z0 (rad/s): where a navigated walk begins."""
    start = env.start_pose[None, :]
    return Plan(found=True, poses=start, z=np.asarray(z0, float).reshape(1, 2), primitives=np.zeros(0, dtype=np.int64),
                iterations=0, nodes=1, closest=float(np.hypot(*(start[0, :2] - np.array(env.goal)))), action="awaf",
                env=env.name, config=None, tree_xy=start[:, :2].copy())


def horizon_as_plan(hp: HorizonPlan, env: Environment, planner_config, wall_s: float = 0.0) -> Plan:
    """A horizon's plan as a ``Plan`` artifact (``driftless plan`` in a scene with movers): its
    strides, marked ``horizon``; ``found`` when it reaches the goal; ``nodes`` the sequences scored.

    Args:
        hp: the search's answer; env: the scene; planner_config: the ``[planner]`` settings;
        wall_s: the search's time (s).
    Returns:
        Plan.
    """
    closest = np.hypot(*(hp.poses[:, :2] - np.array(env.goal)).T)
    return Plan(found=bool(closest[-1] <= env.tolerance), poses=np.array(hp.poses, float), z=np.array(hp.z, float),
                primitives=np.array(hp.primitives, np.int64), iterations=1, nodes=int(hp.sequences),
                closest=float(closest.min()), action="awaf", env=env.name, config=planner_config,
                tree_xy=np.array(hp.poses[:, :2], float), wall_s=wall_s, horizon=True)


class RecedingHorizon:
    """The navigator (module docstring); implements ``policy.Policy``.

    Args:
        gaits: the library's gaits; navigation: its inputs.
    """

    def __init__(self, gaits: list[GaitParams], navigation: Navigation):
        self.gaits, self.nav = list(gaits), navigation
        self._costs: dict = {}

    def _cost(self, env: Environment) -> CostToGo:
        key = id(env)
        if key not in self._costs:
            self._costs[key] = (env, cost_to_go(env, self.nav.config.grid_m))
        return self._costs[key][1]

    def start(self, plan: Plan, env: Environment):
        """Walk from ``plan``'s root in ``env``."""
        self.env, self.space = env, env.inflated_by(self.nav.sway_m, "the CoM sway of the gaits")
        self.cost = self._cost(self.space)
        self.t, self.pose = 0.0, np.array(plan.poses[0], float)
        self.walked, self.run = [], 0
        self.replans, self.found, self.replan_s, self.repaired = 0, [], [], 0
        self.done, self.stop_reason, self.last = False, "", None

    def plan_from(self, pose, z, t: float) -> HorizonPlan:
        """The horizon's plan from a measured pose, z and time (the walk so far as its root)."""
        nav = self.nav
        movers = predict(self.env, t, pose[:2], nav.sensing, nav.sensing_range_m)
        root, run = (self.walked[-1], self.run) if self.walked else (-1, 0)
        return horizon_plan(self.space, nav.awaf, pose, into_box(nav.awaf.box, z), t, movers,
                            self.env.robot_radius + nav.sway_m, nav.durations, self.cost, nav.config, nav.dwell,
                            root, run)

    def choose(self, k: int, state: WalkState) -> int | None:
        """Plan the horizon from the walker's state; its first primitive (None: give up)."""
        if k >= self.nav.config.max_strides:
            self.stop_reason = f"navigator: no goal within {self.nav.config.max_strides} strides; stopped"
            return None
        t0 = time.perf_counter()
        plan = self.plan_from(self.pose, state.z, self.t)
        self.replan_s.append(time.perf_counter() - t0)
        self.replans += 1
        self.found.append((k, plan))
        self.last = plan
        if len(plan.primitives) == 0:
            return self.walked[-1] if self.walked else 0  # no stride is defined: keep walking as before
        return int(plan.primitives[0])

    def observe(self, k: int, primitive: int, outcome: StrideOutcome) -> np.ndarray:
        """Take stride k's outcome: the time, the measured pose; done at the goal. Returns the
        CoM (m) the horizon's plan predicted for the stride's end."""
        self.run = self.run + 1 if self.walked and primitive == self.walked[-1] else 1
        self.walked.append(primitive)
        self.t += outcome.duration
        xy = outcome.com_end[:2].copy()
        self.pose = np.array([xy[0], xy[1], outcome.heading_end])
        if np.hypot(*(xy - np.array(self.env.goal))) <= self.env.tolerance:
            self.done = True
        p = self.last
        return p.poses[1, :2] if p is not None and len(p.poses) > 1 else xy

    def final_target(self) -> np.ndarray:
        """The goal (m)."""
        return np.array(self.env.goal, float)
