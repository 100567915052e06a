"""Plan repair (planning.repair) and a replan's root that keeps the dwell time (planning.rrt)."""

import dataclasses

import numpy as np
import pytest

from driftless.errors import ConfigError
from driftless.planning.environment import load_environment
from driftless.planning.repair import dwell_ok, repair_plan
from driftless.planning.rrt import PlannerConfig, plan

from .conftest import ENV_DIR, Unicycle

Z0 = np.array([0.1, -0.2])


@pytest.fixture(scope="module")
def fig5():
    return load_environment(ENV_DIR / "fig5.toml")


@pytest.fixture(scope="module")
def found(fig5):
    p = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(dwell=2))
    assert p.found
    return p


def test_dwell_ok_counts_the_root_run():
    assert dwell_ok([0, 0, 1, 1, 2], 2) and not dwell_ok([0, 1, 1], 2)
    assert dwell_ok([1, 1, 0], 2, root_primitive=0, root_run=5)  # the root has dwelt: switch at once
    assert not dwell_ok([1, 1], 2, root_primitive=0, root_run=1)  # one stride on 0, then a switch: too soon
    assert dwell_ok([0, 1, 1], 2, root_primitive=0, root_run=1)  # 0 continues its run to 2, then switches
    assert dwell_ok([2, 2], 3)  # the last run may be cut short by the goal


def test_the_remaining_plan_from_its_own_node_is_the_plan(fig5, found):
    """Repair from the plan's k-th node with its k-th z replays the rest of the plan exactly."""
    k = 5
    start = dataclasses.replace(fig5, start=tuple(found.poses[k, :2]), heading_deg=float(np.degrees(found.poses[k, 2])))
    prev = int(found.primitives[k - 1])
    run = next((j for j, q in enumerate(found.primitives[:k][::-1]) if q != prev), k)  # strides on prev so far
    r = repair_plan(start, Unicycle(15.0), found.z[k], found.primitives[k:], 2, prev, run)
    assert r is not None and r.found and r.iterations == 0
    np.testing.assert_allclose(r.poses, found.poses[k:], atol=1e-12)
    assert list(r.primitives) == list(found.primitives[k:])


def test_a_repair_that_misses_the_goal_or_hits_an_obstacle_is_refused(fig5, found):
    off = dataclasses.replace(fig5, start=(fig5.start[0] + 1.5, fig5.start[1]))  # shifted: ends 1.5 m off the goal
    assert repair_plan(off, Unicycle(15.0), Z0, found.primitives) is None
    # a straight walk from the start toward the goal crosses fig5's obstacles
    assert repair_plan(fig5, Unicycle(15.0), Z0, [0] * 200) is None
    # the plan itself, with a root that has not dwelt on another primitive, breaks the dwell
    first = int(found.primitives[0])
    assert repair_plan(fig5, Unicycle(15.0), Z0, found.primitives, 2, (first + 1) % 3, 1) is None


def test_the_search_root_keeps_the_dwell(fig5):
    """A replan's root walking primitive 1 for 1 of N_d = 3 strides continues it for 2 more."""
    p = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(dwell=3), root_primitive=1, root_run=1)
    assert p.found and list(p.primitives[:2]) == [1, 1]
    assert dwell_ok(p.primitives, 3, 1, 1)
    free = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(dwell=3))
    assert free.found
    with pytest.raises(ConfigError, match="root_primitive"):
        plan(fig5, Unicycle(15.0), Z0, PlannerConfig(dwell=3), root_primitive=7, root_run=1)
