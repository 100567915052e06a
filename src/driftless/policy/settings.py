"""The replanning supervisor's settings (``[supervisor]``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import Section, bounded


@dataclass(frozen=True)
class SupervisorConfig(Section):
    """The stride-level replanning supervisor (``policy.supervisor``).

    It replans after a stride whose measured CoM, heading or z is farther than
    ``replan_position_m``, ``replan_heading_rad`` or ``replan_z`` (rad/s) from the plan's
    prediction. Its plans keep ``replan_position_m + replan_clearance_m`` farther from obstacles
    than the nominal plan (the deviation it tolerates, plus what a disturbance adds within one
    stride before the next replan can act). Its RRT searches draw the goal with probability
    ``replan_goal_bias`` (the first plan keeps ``[planner] goal_bias``), for at most
    ``replan_max_iter`` iterations each, restarted with the next seed, ``replan_restarts`` x
    ``replan_max_iter`` iterations in all: a replan has a walk waiting on it.

    A walk gives up after ``max_strides_factor`` times the first plan's strides. A z outside the
    AWAF box B_R for more than ``max_outside_box`` strides in a row counts as an orbit settled
    outside it and is planned from B_R's nearest point, unless it is more than
    ``max_box_distance`` R outside, which stops the walk once it lasts ``max_outside_box``
    strides. ``recovery_primitive`` (a primitive's name; "" is the library's first, the straight
    one) brings a z outside B_R back, dwell permitting; the recovery stride looks
    ``recovery_horizon`` strides ahead (it, then one primitive held).

    In a scene with moving obstacles (the baseline of the receding-horizon navigator) the
    supervisor sees each mover standing where it is at the time of asking: it also replans when the
    plan's next ``mover_lookahead`` strides cross one.
    """

    replan_position_m: float = bounded(0.05, 0.0, 100.0, lo_open=True)
    replan_heading_rad: float = bounded(0.05, 0.0, 10.0, lo_open=True)
    replan_z: float = bounded(0.02, 0.0, 10.0, lo_open=True)
    replan_clearance_m: float = bounded(0.0, 0.0, 100.0)
    replan_goal_bias: float = bounded(0.1, 0.0, 1.0, hi_open=True)
    replan_max_iter: int = bounded(250, 1, 10_000_000)
    replan_restarts: int = bounded(3, 1, 1000)
    max_strides_factor: int = bounded(3, 1, 1000)
    max_outside_box: int = bounded(3, 0, 1000)
    max_box_distance: float = bounded(2.0, 0.0, 1000.0)
    recovery_primitive: str = ""
    recovery_horizon: int = bounded(3, 1, 50)
    mover_lookahead: int = bounded(3, 1, 1000)
