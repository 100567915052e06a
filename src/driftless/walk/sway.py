"""How far the CoM sways off the chord of its stride: the planner's extra clearance."""

from __future__ import annotations

import numpy as np

from ..control.gait import GaitParams
from .walker import Walker


def sway_margin(walker: Walker, gaits: list[GaitParams], fixed_points) -> float:
    """Largest distance of the CoM from the chord of its stride over the primitives' orbits.

    The planner checks straight segments between stride endpoints (Section V-B); inflating the
    obstacles by this much more keeps the executed, swaying CoM path clear as well.

    Args:
        walker: the walker (its samples set the sampling).
        gaits: the primitives' gaits.
        fixed_points: their fixed points z*_p (rad/s).
    Returns:
        The margin (m).
    """
    worst = 0.0
    for g, z in zip(gaits, fixed_points):
        walker.reset(g, z)
        o = walker.stride(g)
        a, b = o.com_start[:2], o.com_end[:2]
        d = (b - a) / np.linalg.norm(b - a)
        c = o.com_path[:, :2] - a
        worst = max(worst, float(np.max(np.abs(d[0] * c[:, 1] - d[1] * c[:, 0]))))
    return worst
