"""The paper's headline numbers with the default configuration (slow: run with `pytest -m slow`)."""

from pathlib import Path

import pytest

from driftless.config import DriftConfig
from driftless.planning import load_environment

FIG5 = Path(__file__).resolve().parents[2] / "environments" / "fig5.toml"


@pytest.mark.slow
def test_table_I_targets(pipe):
    """Theorem 1 issue targets: AWAF mean final drift <= 0.5 mm (paper: 4.7 mm), NWA at least 100x worse."""
    d = pipe.drift(DriftConfig(50, 100, 0)).to_dict()
    assert d["awaf"]["mean_m"] <= 0.0005
    assert d["nwa"]["mean_m"] >= 100 * d["awaf"]["mean_m"]


@pytest.mark.slow
def test_fig5_executed_drift(pipe):
    """fig5 solved with AWAF; executed on the full-order dynamics it drifts at most 1 mm (paper: 3.40 mm)."""
    env = load_environment(FIG5)
    plan = pipe.plan(env, "awaf", seed=0)
    assert plan.found
    ex = pipe.execute(plan, env, "full")
    assert not ex.fell and not ex.collision and ex.reached_goal
    assert ex.final_drift_m <= 0.001
