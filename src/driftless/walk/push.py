"""A push: an impulse on the pelvis during a stride (``driftless push``, the robustness study).
Each walker applies it through its own plant's dynamics (``ModelWalker``: a velocity jump through
the pinned mass matrix; ``MujocoWalker``: a force on the pelvis over MuJoCo steps)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Push:
    """step: the stride's step it acts in (0: the first, 1: the second); phase: where, as a
    fraction of the step's theta range [theta+, theta-], in [0, 1); impulse: (P_x, P_y) or
    (P_x, P_y, P_z) in the world (N s). A step that touches down before the phase is reached
    takes no push."""

    step: int
    phase: float
    impulse: tuple[float, ...]

    @property
    def vector(self) -> np.ndarray:
        """The impulse as a world 3-vector (N s)."""
        P = np.zeros(3)
        P[:len(self.impulse)] = self.impulse
        return P
