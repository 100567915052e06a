"""Fixtures for the planner tests: a synthetic unicycle action model and the shipped environments."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from driftless.arc import ArcBatch

ENV_DIR = Path(__file__).resolve().parents[2] / "environments"
SHIPPED = ("fig5", "corridor", "maze")


class Unicycle:
    """Fixed arcs: stride ``length``; primitive 0 straight, 1 left, 2 right by ``turn_deg`` per stride.

    The CoM moves along the chord of a circular arc (s = dq1 / 2); z is unchanged. Primitives listed
    in ``failing`` always report ok=False.
    """

    name = "unicycle"
    primitives = ("straight", "left", "right")

    def __init__(self, turn_deg: float = 15.0, length: float = 0.68, failing: tuple[int, ...] = ()):
        dq = math.radians(turn_deg)
        self.dq1 = (0.0, dq, -dq)
        self.length = length
        self.failing = failing

    def batch(self, p: int, Z: np.ndarray) -> ArcBatch:
        n = len(Z)
        return ArcBatch(
            z_next=np.array(Z, dtype=float),
            dq1=np.full(n, self.dq1[p]),
            l=np.full(n, self.length),
            s=np.full(n, self.dq1[p] / 2),
            ok=np.full(n, p not in self.failing),
        )


@pytest.fixture
def env_dir() -> Path:
    return ENV_DIR
