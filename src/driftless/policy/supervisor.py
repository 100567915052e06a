"""The stride-level replanning supervisor: a plan followed on a walker that is not the model, or
that is pushed, replanned from the measured state when it strays (docs/architecture.md §9).

After every stride it compares the measured CoM, heading and z with the current plan's
prediction and, beyond the ``[supervisor] replan_*`` thresholds, plans again from the measured
state (``policy.replan``): first by repairing the plan (the rest of its primitives replayed
through AWAF, ``planning.repair``; adopted when it stays free, keeps the dwell and still ends at
the goal), else by new RRT searches over AWAF, in narrowing spaces. A z outside the AWAF box B_R
is first brought back by walking the recovery primitive, or the next primitive whose predicted
strides can stay in free space (``policy.recovery``). When it is still outside after
``max_outside_box`` strides, the plant's own orbit lies outside B_R (a plant that is not the model
has its own fixed points): the supervisor then plans from the point of B_R nearest to z, where the
fits hold, and corrects the error stride by stride like any other; it stops the walk (not a fall,
not reached) only when z stays more than ``max_box_distance`` R outside B_R for
``max_outside_box`` strides in a row (a push kicks z that far, but for a stride or two). When no
plan is found at all, the robot takes the recovery stride rather than the stale plan's, and plans
again after it.

In a scene with moving obstacles the supervisor is the navigator's baseline, a static planner
that replans: it sees every mover standing where it is when it asks (``Environment.at``), and it
also replans when the plan's next ``mover_lookahead`` strides cross a mover so placed (in its
nominal space: its spaces' second, or its only one).

The dwell N_d of Theorem 1 holds across replans: the walk never switches primitive before N_d
strides on one (the recovery included), and a replan's root carries the primitive being walked and
its run, so neither the repair nor the search switches early.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..arcs.actions import AWAF
from ..control.gait import GaitParams
from ..errors import ConfigError
from ..planning.environment import Environment
from ..planning.plan import Plan
from ..planning.settings import PlannerConfig
from ..walk.outcome import StrideOutcome, WalkState
from .recovery import box_distance, into_box, recovery_primitive
from .replan import replan
from .settings import SupervisorConfig


@dataclass(frozen=True)
class SupervisorInputs:
    """What the supervisor plans with: the AWAF actions, the spaces its strides are checked in (in
    order of preference: obstacles inflated by less and less, down to the environment itself; none:
    no stride is checked and no replan searched) and the PlannerConfig of its searches (with the
    certificate's dwell)."""

    awaf: AWAF
    spaces: tuple[Environment, ...]
    planner: PlannerConfig


def recovery_index(gaits: list[GaitParams], name: str) -> int:
    """The index of ``[supervisor] recovery_primitive`` among the library's gaits ("" : the first).

    Raises:
        ConfigError: no primitive of that name.
    """
    if not name:
        return 0
    names = [g.name for g in gaits]
    if name not in names:
        raise ConfigError(f"[supervisor] recovery_primitive: {name!r} is not a primitive of the library "
                          f"(it has {names})", "recovery_primitive", name)
    return names.index(name)


class ReplanningSupervisor:
    """The replanning policy (module docstring); implements ``policy.Policy``.

    Args:
        gaits: the library's gaits, indexed by primitive.
        inputs: AWAF, the spaces and the searches' PlannerConfig.
        config: the ``[supervisor]`` settings.
    """

    def __init__(self, gaits: list[GaitParams], inputs: SupervisorInputs, config: SupervisorConfig):
        self.gaits, self.inputs, self.config = list(gaits), inputs, config
        self.recovery = recovery_index(self.gaits, config.recovery_primitive)
        self.box = inputs.awaf.box
        self.dwell = inputs.planner.dwell

    def start(self, plan: Plan, env: Environment):
        """Follow ``plan`` in ``env`` from its root."""
        c = self.config
        self.cur, self.i, self.env, self.goal = plan, 0, env, np.array(env.goal)
        self.budget = c.max_strides_factor * len(plan.primitives)
        self.far_r = c.max_box_distance * self.box.radius
        self.walked, self.run = [], 0  # run: strides on walked[-1]
        self.outside, self.far, self.pose = 0, 0, np.array(plan.poses[0], float)
        self.stale = False  # the last replan found no plan: the plan followed leads where the robot is not
        self.replans, self.found, self.replan_s, self.repaired = 0, [], [], 0
        self.done, self.stop_reason = False, ""
        self.t, self.spaces = 0.0, self._spaces_at(0.0)

    def _spaces_at(self, t: float) -> tuple[Environment, ...]:
        """The spaces with every mover standing where it is at time t (s); a space whose movers
        would then cover its goal keeps them moving (unseen by its planner) for that time."""
        if not self.env.movers:
            return self.inputs.spaces
        out = []
        for space in self.inputs.spaces:
            try:
                out.append(space.at(t))
            except ConfigError:
                out.append(space)
        return tuple(out)

    def _blocked_ahead(self) -> bool:
        """The plan's next ``mover_lookahead`` strides cross a mover where it stands now."""
        if not self.env.movers:
            return False
        ahead = self.cur.poses[self.i:self.i + self.config.mover_lookahead + 1, :2]
        space = self.spaces[min(1, len(self.spaces) - 1)] if self.spaces else None
        return bool(space is not None and len(ahead) > 1 and not space.segments_free(ahead[:-1], ahead[1:]).all())

    def choose(self, k: int, state: WalkState) -> int | None:
        """The primitive of stride k from ``state``; None: stop (``stop_reason`` says why)."""
        if k >= self.budget:
            return None
        c, z = self.config, state.z
        back_in_box = self.box.contains(z[None, :])[0]
        self.outside = 0 if back_in_box else self.outside + 1
        self.far = self.far + 1 if box_distance(self.box, z) > self.far_r else 0  # a push's kick is transient
        settled = self.outside > c.max_outside_box  # z did not come back: the plant's own orbit lies outside B_R
        if self.far > c.max_outside_box:
            self.stop_reason = (f"supervisor: z = {np.round(z, 4).tolist()} stayed more than {c.max_box_distance:g} R = "
                                f"{self.far_r:g} outside B_R for {c.max_outside_box} strides; stopped")
            return None
        planned = int(self.cur.primitives[self.i]) if self.i < len(self.cur.primitives) else self.recovery
        if self.walked and self.run < self.dwell:
            return self.walked[-1]  # the dwell time: no switch before N_d strides on a primitive
        if (back_in_box or settled) and not self.stale:
            return planned
        # z outside B_R, or no plan from here: the stride that stays clear, then plan again
        order = [self.recovery, planned] + list(range(len(self.gaits)))
        return recovery_primitive(self.inputs.awaf, self.spaces, z, self.pose, list(dict.fromkeys(order)),
                                  c.recovery_horizon)

    def observe(self, k: int, primitive: int, outcome: StrideOutcome) -> np.ndarray:
        """Take stride k's outcome: replan when it strayed. Returns the CoM (m) the plan followed
        predicted for the stride's end."""
        self.run = self.run + 1 if self.walked and primitive == self.walked[-1] else 1
        self.walked.append(primitive)
        self.i += 1
        xy = outcome.com_end[:2].copy()
        pred = self.cur.poses[min(self.i, len(self.cur.poses) - 1)]
        if np.hypot(*(xy - self.goal)) <= self.env.tolerance:
            self.done = True
            return pred[:2]
        self.pose = np.array([xy[0], xy[1], outcome.heading_end])
        self.t += outcome.duration
        self.spaces = self._spaces_at(self.t)
        if (self._strayed(outcome, pred, float(np.hypot(*(xy - pred[:2])))) or self._blocked_ahead()) and \
                self._plannable(outcome.z_next):
            self._replan(k, xy, outcome.z_next, primitive)
        return pred[:2]

    def final_target(self) -> np.ndarray:
        """The CoM (m) the last plan followed predicted at its end."""
        return self.cur.poses[-1, :2]

    def _strayed(self, outcome: StrideOutcome, pred, dev: float) -> bool:
        c, cur, i = self.config, self.cur, self.i
        zp = cur.z[min(i, len(cur.z) - 1)]
        dh = (self.pose[2] - pred[2] + np.pi) % (2 * np.pi) - np.pi
        return (self.stale or dev > c.replan_position_m or abs(dh) > c.replan_heading_rad
                or np.max(np.abs(outcome.z_next - zp)) > c.replan_z or i >= len(cur.primitives))

    def _plannable(self, z) -> bool:
        """z lies in B_R, or has settled outside it but within max_box_distance R (planned from
        B_R's nearest point); else z first has to come back (walking the recovery primitive)."""
        return bool(self.box.contains(z[None, :])[0] or (
            self.outside + 1 > self.config.max_outside_box and box_distance(self.box, z) <= self.far_r))

    def _replan(self, k: int, xy, z, primitive: int):
        t0 = time.perf_counter()
        inp = self.inputs
        new, was_repair = replan(self.spaces, xy, self.pose[2], inp.awaf, into_box(self.box, z),
                                 self.cur.primitives[self.i:], self.dwell, primitive, self.run, inp.planner,
                                 self.config.replan_restarts)
        if new is None:  # the CoM is inside an obstacle's clearance: no plan from there
            self.stale = True  # the next stride is the recovery stride
            return
        self.replan_s.append(time.perf_counter() - t0)
        self.replans += 1
        self.repaired += was_repair
        self.stale = not new.found
        if new.found:
            self.cur, self.i = new, 0
            self.found.append((k + 1, new))
