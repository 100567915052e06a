import json
from pathlib import Path

import numpy as np
import pytest

from driftless.model.params import RobotParams
from driftless.control.gait import GaitParams
from driftless.model.robot import BipedModel

# The feasibility prototype's straight gait pf01k (the subset of its gait file the tests read).
REFERENCE = Path(__file__).resolve().parent / "data" / "prototype_reference.json"


@pytest.fixture(scope="session")
def model():
    return BipedModel(RobotParams())


@pytest.fixture(scope="session")
def reference():
    """The prototype reference data; a missing or unreadable file fails the tests that need it."""
    if not REFERENCE.is_file():
        pytest.fail(f"reference data {REFERENCE} is missing (it is part of the repository)")
    return json.loads(REFERENCE.read_text())


@pytest.fixture(scope="session")
def pf01k(reference):
    """The prototype's straight base gait (same conventions as ours for beta = 0)."""
    g = reference["gaits"][0]
    b = g["base"]
    return GaitParams(np.array(b["alpha_rows_q3_to_q9"]), b["theta_minus"], name="pf01k"), g


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def returns_of(monkeypatch):
    """Record what a method returns: ``returns_of(cls, name)`` patches ``cls.name`` for the test and
    gives the list its calls fill."""
    def spy(cls, name: str) -> list:
        real, seen = getattr(cls, name), []

        def recorded(self, *args):
            out = real(self, *args)
            seen.append(out)
            return out
        monkeypatch.setattr(cls, name, recorded)
        return seen
    return spy
