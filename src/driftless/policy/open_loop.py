"""The open-loop policy: the plan's primitives, stride by stride, whatever happens (paper
Section V-B: a plan executed on the full-order dynamics)."""

from __future__ import annotations

import numpy as np

from ..control.gait import GaitParams
from ..planning.environment import Environment
from ..planning.plan import Plan
from ..walk.outcome import StrideOutcome, WalkState


class OpenLoop:
    """Walk the plan's primitive sequence; implements ``policy.Policy``.

    Args:
        gaits: the library's gaits, indexed by primitive.
    """

    def __init__(self, gaits: list[GaitParams]):
        self.gaits = list(gaits)

    def start(self, plan: Plan, env: Environment | None):
        """Follow ``plan`` from its root."""
        self.plan, self.done, self.stop_reason = plan, len(plan.primitives) == 0, ""
        self.replans, self.found, self.replan_s, self.repaired = 0, [], [], 0

    def choose(self, k: int, state: WalkState) -> int | None:
        """The plan's k-th primitive (None past its end)."""
        return int(self.plan.primitives[k]) if k < len(self.plan.primitives) else None

    def observe(self, k: int, primitive: int, outcome: StrideOutcome) -> np.ndarray:
        """The plan's CoM (m) at the end of stride k."""
        self.done = k + 1 >= len(self.plan.primitives)
        return self.plan.poses[k + 1, :2]

    def final_target(self) -> np.ndarray:
        """The plan's final CoM (m)."""
        return self.plan.poses[-1, :2]
