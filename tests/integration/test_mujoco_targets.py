"""Issue 16's targets in MuJoCo (slow: about 3 minutes; run with -m slow): R1 walks 100 strides,
and the AWAF plans of fig5 and of the corridor reach their goals under the replanning supervisor
with no collision and no fall."""

from pathlib import Path

import numpy as np
import pytest

from driftless.planning import load_environment

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]


def test_r1_walks_100_strides_in_mujoco(pipe):
    lib = pipe.library
    w = pipe.walker_spec("mujoco").build()
    w.reset(lib.gaits[0], np.array(lib.reports[0].z_star), (0.0, 0.0, 0.0))
    for _ in range(100):
        w.stride(lib.gaits[0])  # a fall raises


@pytest.mark.parametrize("name", ["fig5", "corridor"])
def test_replanned_awaf_plan_reaches_the_goal_in_mujoco(pipe, name):
    env = load_environment(ROOT / "environments" / f"{name}.toml")
    plan = pipe.plan(env, "awaf")
    ex = pipe.execute(plan, env, "mujoco", replan=True)
    assert ex.reached_goal and not ex.collision and not ex.fell, (ex.failure, ex.strides, ex.replan_count)
