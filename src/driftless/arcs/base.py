"""The walking-arc action interface shared by NWA, WAF and AWAF (paper (16)-(18), Section V-B).

An action model maps (primitive p, reduced state z) to (z_next, dq1, l, s): the next pre-impact
state, the heading change, and the CoM displacement over the stride in polar form in the heading
frame at the start of the stride. The planner advances a pose (X, Y, Theta) by

    X' = X + l cos(Theta + s),  Y' = Y + l sin(Theta + s),  Theta' = Theta + dq1,  z' = z_next.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class ArcBatch:
    """Action outputs for n states (arrays of length n; z_next has shape (n, 2))."""

    z_next: np.ndarray
    dq1: np.ndarray
    l: np.ndarray
    s: np.ndarray
    ok: np.ndarray  # bool: False where the action failed (fall) or z left the model's domain


class ActionModel(Protocol):
    name: str  # "nwa", "waf" or "awaf"
    primitives: tuple[str, ...]

    def batch(self, p: int, Z: np.ndarray) -> ArcBatch:  # Z: (n, 2)
        ...


def advance(pose: np.ndarray, arc: ArcBatch) -> np.ndarray:
    """New poses (n, 3) = (X, Y, Theta) after applying ``arc`` at ``pose`` ((n, 3) or (3,))."""
    pose = np.atleast_2d(pose)
    X, Y, T = pose[:, 0], pose[:, 1], pose[:, 2]
    return np.column_stack([X + arc.l * np.cos(T + arc.s), Y + arc.l * np.sin(T + arc.s), T + arc.dq1])
