"""The receding-horizon navigator walked on the full-order model among movers (issue 29): the dwell
across re-plans, the first horizon as a plan artifact, the replanning baseline that sees movers
standing, and robustness trials that draw the movers."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from driftless.config import RunConfig
from driftless.errors import ConfigError
from driftless.experiments.moving import moving_curves, scene_variants
from driftless.experiments.robustness import RobustnessConfig, robustness_study
from driftless.pipeline import Pipeline
from driftless.planning import load_environment
from driftless.planning.plan import Plan
from driftless.policy import ReplanningSupervisor, run

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def pipe():
    return Pipeline(RunConfig(), progress=False)


@pytest.fixture(scope="module")
def crossing():
    return load_environment(ROOT / "environments" / "crossing.toml")


def _runs(primitives) -> np.ndarray:
    p = np.asarray(primitives)
    cuts = np.flatnonzero(np.diff(p)) + 1
    return np.diff(np.concatenate([[0], cuts, [len(p)]]))


def test_every_executed_switch_keeps_the_dwell(pipe, crossing):
    """With N_d = 3 the walked sequence has no run shorter than 3 strides but its last (Theorem 1's
    switching condition across re-plans), and the walk still reaches the goal untouched; with N_d = 1
    the same scene does switch after a single stride, so the check can fail."""
    free = pipe.navigate(crossing.reseeded(3))
    assert free.reached_goal and not free.collision and _runs(free.primitives)[:-1].min() == 1
    slow = pipe.with_config(planner={"dwell": 3})
    assert slow.navigation().dwell == 3
    for seed in (0, 3):
        ex = slow.navigate(crossing.reseeded(seed))
        assert ex.reached_goal and not ex.collision and not ex.fell, ex.failure
        runs = _runs(ex.primitives)
        assert len(runs) == 1 or runs[:-1].min() >= 3, list(ex.primitives)


def test_a_navigated_walk_keeps_clear_of_movers_where_they_are(pipe, crossing):
    """The walk's least room is the scene's clearance at each recorded instant (movers where they
    were then), and it is positive: no collision, and the judge agrees with the record."""
    env = crossing.reseeded(7)
    ex = pipe.navigate(env)
    room = env.clearance_at(ex.path_xy, ex.path_t)
    assert ex.reached_goal and not ex.collision
    assert ex.min_clearance_m == pytest.approx(room.min(), abs=1e-9) and room.min() > 0
    still = env.at(0.0).clearance_at(ex.path_xy, np.zeros(len(ex.path_xy)))  # movers frozen at t = 0
    assert not np.allclose(room, still)  # they did move


def test_the_first_horizon_is_a_plan_marked_as_such(pipe, crossing, tmp_path):
    from driftless.planning.plan import load_plan, save_plan
    plan, hp = pipe.first_horizon(crossing)
    assert plan.horizon and plan.strides == pipe.cfg.horizon.strides and hp.free
    assert np.array_equal(plan.primitives, hp.primitives) and np.allclose(plan.poses[0], crossing.start_pose)
    assert not plan.found  # 13 m away: five strides do not reach it
    path = save_plan(tmp_path / "h.json", plan, crossing, pipe.library.config())
    back, env = load_plan(path, pipe.library.config(), 3)
    assert back.horizon and np.array_equal(back.poses, plan.poses) and len(env.movers) == 3
    static, _ = load_plan(save_plan(tmp_path / "s.json", dataclasses.replace(plan, horizon=False), crossing,
                                    pipe.library.config()))
    assert not static.horizon and "horizon" not in static.to_dict()  # static plans' files are as before


def test_the_baseline_sees_movers_standing_and_replans_around_them(pipe, crossing):
    """The supervisor in a scene with movers: its spaces at time t hold each mover where it is
    then, as a standing obstacle; a mover parked on the plan's next strides makes it replan."""
    env = crossing.with_mover_speed(0.2)
    plan, sup_in = pipe.robustness_run(env, "replan")
    sup = ReplanningSupervisor(pipe.library.gaits, sup_in.inputs, sup_in.config)
    sup.start(plan, env)
    for t in (0.0, 20.0):
        spaces = sup._spaces_at(t)
        assert all(not s.movers for s in spaces)
        frozen = spaces[-1]
        for i in env.movers:
            c = np.array(env.obstacles[i].center) + env.obstacles[i].motion.offset(t)
            assert not frozen.point_free(*c)
    # a mover parked on the plan's third stride: the walk's first stride is followed by a replan
    mid = plan.poses[3, :2]
    parked = dataclasses.replace(env, obstacles=env.obstacles + (dataclasses.replace(
        env.obstacles[env.movers[0]], center=tuple(mid),
        motion=env.obstacles[env.movers[0]].motion.at_speed(0.01)),))
    sup_p = pipe.supervision(parked)
    ex = run(plan, parked, pipe.walker_spec().build(),
             ReplanningSupervisor(pipe.library.gaits, sup_p.inputs, sup_p.config), None, "full+replan")
    quiet = run(plan, env.with_movers(0), pipe.walker_spec().build(),
                ReplanningSupervisor(pipe.library.gaits, sup_in.inputs, sup_in.config), None, "full+replan")
    assert ex.replans and ex.replans[0][0] == 1  # replanned right after the first stride
    assert ex.min_clearance_m > 0 and ex.reached_goal
    assert not quiet.replans or quiet.replans[0][0] > 1


def test_robustness_trials_draw_the_movers(pipe, crossing):
    """Each trial of a moving scene draws its movers from the trial's seed: the same study twice is
    the same, two trials differ, and a static scene's trials draw nothing new."""
    root, nav = pipe.robustness_run(crossing, "horizon")
    assert isinstance(root, Plan) and root.strides == 0
    study = RobustnessConfig(2, 5, policy="horizon")
    a = robustness_study(pipe.walker_spec(), pipe.library.gaits, root, crossing, study, nav, progress=False)
    b = robustness_study(pipe.walker_spec(), pipe.library.gaits, root, crossing, study, nav, progress=False)
    assert a.trials == b.trials and a.summary()["movers"] == 3
    assert a.trials[0] != a.trials[1]  # different movers, different walks
    assert all(t.reached and not t.collision for t in a.trials)
    with pytest.raises(ConfigError, match="Navigation"):
        robustness_study(pipe.walker_spec(), pipe.library.gaits, root, crossing, study, None, progress=False)


def test_scene_variants_set_speed_and_number(crossing):
    v = scene_variants(crossing, (0.25,), (1,))
    fast, few = v[("speed", 0.25)], v[("count", 1)]
    m = fast.obstacles[fast.movers[0]].motion
    assert m.top_speed() == pytest.approx(0.25, rel=1e-6)
    assert len(few.movers) == 1 and len(few.obstacles) == len(crossing.obstacles) - 2
    kept = few.obstacles[few.movers[0]].motion
    assert np.array_equal(kept.offset(12.0), crossing.obstacles[crossing.movers[0]].motion.offset(12.0))
    for bad in (4, -1, 1.5, True):
        with pytest.raises(ConfigError, match="movers"):
            crossing.with_movers(bad)
    for bad in (0.0, -0.3, 11.0, float("nan")):
        with pytest.raises(ConfigError, match="speed"):
            crossing.with_mover_speed(bad)


def test_the_moving_study_counts_success_as_reached_and_untouched(pipe, crossing):
    variants = scene_variants(crossing, (0.3,), (1,))
    runs = {k: {p: pipe.robustness_run(e, p) for p in ("horizon", "replan")} for k, e in variants.items()}
    c = moving_curves(pipe.walker_spec(), pipe.library.gaits, variants, runs, 2, 0, 0.39, progress=False)
    assert c.speeds == (0.3,) and c.counts == (1,) and c.trials == 2 and c.scene == "crossing"
    for policy in ("horizon", "replan"):
        for rates, hits in ((c.success_speed[policy], c.collisions_speed[policy]),
                            (c.success_count[policy], c.collisions_count[policy])):
            assert len(rates) == 1 and 0 <= rates[0] <= 1 and rates[0] <= 1 - hits[0] / 2
    assert c.success_speed["horizon"] == [1.0]
    d = c.to_dict()
    assert set(d) >= {"speeds", "counts", "success_speed", "success_count", "robot_speed"}
