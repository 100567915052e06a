import json

import numpy as np
import pytest

from driftless.arc import ArcBatch, advance
from driftless.errors import ConfigError
from driftless.planning.environment import Environment, load_environment
from driftless.planning.rrt import Plan, PlannerConfig, plan

from .conftest import ENV_DIR, SHIPPED, Unicycle

Z0 = np.array([0.1, -0.2])


class Contracting(Unicycle):
    """A unicycle whose z moves toward a per-primitive point and whose stride length depends on z."""

    name = "contracting"

    def batch(self, p, Z):
        arc = super().batch(p, Z)
        return ArcBatch(0.5 * Z + np.array([0.1 * p, -0.05]), arc.dq1, arc.l * (1 + 0.2 * Z[:, 0]),
                        arc.s + 0.1 * Z[:, 1], arc.ok)


@pytest.fixture(scope="module")
def fig5() -> Environment:
    return load_environment(ENV_DIR / "fig5.toml")


def _runs(primitives) -> list[int]:
    """Lengths of the runs of equal primitives."""
    cuts = np.flatnonzero(np.diff(primitives)) + 1
    return np.diff(np.concatenate([[0], cuts, [len(primitives)]])).tolist()


def _same(a: Plan, b: Plan) -> bool:
    da, db = a.to_dict(), b.to_dict()
    assert "wall_s" not in da  # timings are kept out of the artifact (byte-reproducible plans)
    return da == db


@pytest.mark.parametrize("dwell", [1, 2, 3])
def test_dwell_time_is_respected(fig5, dwell):
    p = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(dwell=dwell))
    assert p.found
    runs = _runs(p.primitives)
    assert len(runs) > 3  # the plan does switch
    assert min(runs[:-1]) >= dwell  # every run but the last (cut by the goal) lasts N_d strides
    if dwell == 1:
        assert min(runs[:-1]) < 3  # without a dwell constraint short runs do occur


def test_plan_is_the_chain_of_its_actions(fig5):
    model = Contracting(30.0)
    p = plan(fig5, model, Z0, PlannerConfig(seed=3))
    assert p.found and p.strides == len(p.poses) - 1 == len(p.z) - 1
    assert np.allclose(p.poses[0], fig5.start_pose) and np.allclose(p.z[0], Z0)
    pose, z = fig5.start_pose, Z0[None]
    for i, prim in enumerate(p.primitives):
        arc = model.batch(int(prim), z)
        pose, z = advance(pose, arc)[0], arc.z_next
        np.testing.assert_allclose(p.poses[i + 1], pose, atol=1e-12)
        np.testing.assert_allclose(p.z[i + 1], z[0], atol=1e-12)
    assert np.hypot(*(pose[:2] - fig5.goal)) <= fig5.tolerance
    assert np.isclose(p.closest, np.hypot(*(pose[:2] - fig5.goal)))
    assert fig5.segments_free(p.poses[:-1, :2], p.poses[1:, :2]).all()


def test_deterministic_per_seed(fig5):
    a, b = (plan(fig5, Unicycle(15.0), Z0, PlannerConfig(seed=7)) for _ in range(2))
    assert _same(a, b)
    c = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(seed=8))
    assert not _same(a, c)
    assert c.found and not np.array_equal(a.tree_xy[: len(c.tree_xy)], c.tree_xy[: len(a.tree_xy)])


@pytest.mark.parametrize("turn_deg", [15.0, 45.0])
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_environments_are_solvable(env_dir, name, turn_deg):
    env = load_environment(env_dir / f"{name}.toml")
    p = plan(env, Unicycle(turn_deg), Z0, PlannerConfig(dwell=2))
    assert p.found and p.closest <= env.tolerance
    assert p.env == name and p.action == "unicycle"
    assert env.segments_free(p.poses[:-1, :2], p.poses[1:, :2]).all()
    assert env.points_free(p.tree_xy).all()


def test_fig5_is_solved(fig5):
    """Timing belongs in benchmarks/; here only that the default budget suffices."""
    p = plan(fig5, Unicycle(15.0), Z0)
    assert p.found and p.strides > 20


def test_no_plan_within_n_iterations(fig5):
    p = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(max_iter=50))
    assert not p.found and p.iterations == 50
    assert p.closest > fig5.tolerance
    assert np.isclose(np.hypot(*(p.poses[-1, :2] - fig5.goal)), p.closest)  # path to the closest node


def test_exhausted_tree_stops_early():
    box = Environment(name="box", bounds=(0.0, 2.0, 0.0, 2.0), robot_radius=0.3, start=(1.0, 1.0),
                      heading_deg=0.0, goal=(1.6, 1.6), tolerance=0.1)
    p = plan(box, Unicycle(15.0), Z0, PlannerConfig(max_iter=1000))
    assert not p.found and p.iterations < 1000 and p.nodes == 4  # the root and its three children
    assert p.closest > box.tolerance


def test_failing_actions_are_pruned(fig5):
    p = plan(fig5, Unicycle(45.0, failing=(2,)), Z0, PlannerConfig(max_iter=3000))
    assert p.strides > 0 and 2 not in p.primitives and 1 in p.primitives


def test_start_within_gamma():
    env = Environment(name="near", bounds=(0.0, 5.0, 0.0, 5.0), robot_radius=0.3, start=(1.0, 1.0),
                      heading_deg=0.0, goal=(1.2, 1.0), tolerance=0.5)
    p = plan(env, Unicycle(), Z0)
    assert p.found and p.strides == 0 and p.iterations == 0


def test_goal_bias_speeds_up_an_open_field():
    env = Environment(name="open", bounds=(-2.0, 30.0, -2.0, 30.0), robot_radius=0.3, start=(0.0, 0.0),
                      heading_deg=0.0, goal=(25.0, 25.0), tolerance=0.5)
    plain = plan(env, Unicycle(45.0), Z0)
    biased = plan(env, Unicycle(45.0), Z0, PlannerConfig(goal_bias=0.5))
    assert plain.found and biased.found and biased.iterations < plain.iterations / 2


def test_plan_json_round_trip(fig5):
    p = plan(fig5, Unicycle(15.0), Z0, PlannerConfig(seed=2, dwell=2))
    again = Plan.from_dict(json.loads(json.dumps(p.to_dict())))
    assert again.to_dict() == p.to_dict()
    assert again.config == p.config and again.primitives.dtype.kind == "i"


@pytest.mark.parametrize("kwargs, field", [
    ({"max_iter": 0}, "max_iter"), ({"dwell": 0}, "dwell"), ({"dwell": 1.5}, "dwell"),
    ({"seed": -1}, "seed"), ({"goal_bias": 1.0}, "goal_bias"), ({"goal_bias": -0.1}, "goal_bias"),
])
def test_planner_config_is_validated(kwargs, field):
    with pytest.raises(ConfigError, match=field) as info:
        PlannerConfig(**kwargs).validate()
    assert info.value.field == field
    with pytest.raises(ConfigError):
        PlannerConfig.from_dict({"max_iters": 10})
