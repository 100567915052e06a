import json
from pathlib import Path

import numpy as np
import pytest

from driftless.config import RobotParams
from driftless.control.gait import GaitParams
from driftless.model.robot import BipedModel

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference" / "prototype-gaits.json"


@pytest.fixture(scope="session")
def model():
    return BipedModel(RobotParams())


@pytest.fixture(scope="session")
def reference():
    if not REFERENCE.is_file():
        pytest.skip("shared/reference/prototype-gaits.json not available")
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
