"""Moving obstacles (issue 29): their motion, the space-time check of a stride, the receding-horizon
search, and bad motion data."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from driftless.arc import ArcBatch
from driftless.errors import ConfigError
from driftless.planning.cost_to_go import cost_to_go
from driftless.planning.environment import Environment
from driftless.planning.horizon import HorizonConfig, horizon_plan
from driftless.planning.motion import Motion
from driftless.planning.spacetime import predict, strides_clearance

BOUNDS = (-2.0, 12.0, -5.0, 5.0)


def _scene(motion=None, center=(5.0, -3.0), goal=(10.0, 0.0), **kw) -> Environment:
    obstacles = [{"type": "circle", "center": list(center), "radius": 0.3} | ({"motion": motion} if motion else {})]
    return Environment.from_dict({"name": "t", "bounds": list(BOUNDS), "robot_radius": 0.3,
                                  "start": {"x": 0.0, "y": 0.0, "heading_deg": 0.0},
                                  "goal": {"x": goal[0], "y": goal[1], "tolerance": 0.5}, "obstacles": obstacles}, **kw)


def test_motions_go_where_their_tables_say():
    v = Motion({"type": "velocity", "velocity": [0.3, -0.4]}, (0.0, 0.0), BOUNDS)
    assert np.allclose(v.offset(10.0), [3.0, -4.0]) and np.allclose(v.velocity(5.0), [0.3, -0.4])
    w = Motion({"type": "waypoints", "points": [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]], "speed": 0.5, "loop": False},
               (0.0, 0.0), BOUNDS)
    assert np.allclose(w.offset([0.0, 4.0, 8.0, 12.0, 16.0]), [[0, 0], [2, 0], [2, 2], [2, 0], [0, 0]], atol=1e-9)
    p = Motion({"type": "pedestrian", "speed": 0.5, "heading_deg": 90.0, "seed": 1}, (0.0, 0.0), (-1, 1, -1, 1))
    path = p.offset(np.arange(0.0, 200.0, 0.05))
    assert np.all(np.abs(path) <= 1.0 + 1e-9)  # turned back from the bounds
    assert p.top_speed() == pytest.approx(0.5)
    again = Motion(p.table, p.origin, p.bounds)
    assert np.array_equal(again.offset(37.0), p.offset(37.0))  # seeded
    assert not np.array_equal(p.reseeded(4).offset(37.0), p.offset(37.0))


def test_a_trial_draws_speed_and_start_within_their_ranges():
    table = {"type": "velocity", "velocity": [1.0, 0.0], "speed_range": [0.2, 0.4], "start_range_s": [0.0, 10.0]}
    for seed in range(5):
        m = Motion(table, (0.0, 0.0), BOUNDS, trial_seed=seed)
        speed = np.hypot(*m.velocity(3.0))
        start = m.offset(0.0)[0] / speed
        assert 0.2 <= speed <= 0.4 and 0.0 <= start <= 10.0 + 1e-9
    assert Motion(table, (0.0, 0.0), BOUNDS).offset(1.0)[0] == pytest.approx(0.2)  # no trial: the low ends


def test_the_scene_at_a_time_and_the_room_a_walk_keeps():
    env = _scene({"type": "velocity", "velocity": [0.0, 1.0]})
    assert env.movers == (0,) and env.at(3.0).obstacles[0].center == pytest.approx((5.0, 0.0))
    assert not env.at(3.0).movers and env.at(3.0).blocked.contains(shapely.Point(5.0, 0.0))
    assert not env.blocked.contains(shapely.Point(5.0, -3.0))  # the planners of static scenes see none of it
    room = env.clearance_at(np.array([[5.0, 0.0], [5.0, 0.0]]), np.array([0.0, 3.0]))
    assert room[0] == pytest.approx(3.0 - 0.3 - 0.3) and room[1] < 0  # it is there at t = 3 s


def _stride(x0, x1, t0, T):
    return np.array([[x0, 0.0]]), np.array([[x1, 0.0]]), np.array([t0]), np.array([T])


def test_a_stride_after_the_mover_has_passed_is_free_and_earlier_it_collides():
    """A mover crossing x = 5 northwards at 1 m/s passes y = 0 at t = 3 s. A stride along y = 0
    from x = 4 to x = 6 lasting 2 s: started at t = 6 s, the mover is 3 m on (free); started at
    t = 2 s, it meets the mover (collides)."""
    env = _scene({"type": "velocity", "velocity": [0.0, 1.0]})
    movers = predict(env, 0.0, (0.0, 0.0))
    late = strides_clearance(*_stride(4.0, 6.0, 6.0, 2.0), movers, 0.47, 12)
    early = strides_clearance(*_stride(4.0, 6.0, 2.0, 2.0), movers, 0.47, 12)
    assert late[0] > 0.5 and early[0] < 0
    assert strides_clearance(*_stride(4.0, 6.0, 2.0, 2.0), [], 0.47, 12)[0] == np.inf


def test_range_sensing_sees_near_movers_at_their_present_velocity():
    env = _scene({"type": "waypoints", "points": [[5.0, -3.0], [5.0, 3.0]], "speed": 1.0, "loop": False})
    assert predict(env, 0.0, (0.0, 0.0), "range", 2.0) == []  # 5.8 m away: unseen
    seen = predict(env, 1.0, (4.0, -2.0), "range", 2.0)
    assert len(seen) == 1 and np.allclose(seen[0].offset(3.0), [0.0, 3.0], atol=1e-6)  # straight on
    assert np.allclose(predict(env, 1.0, (4.0, -2.0))[0].offset(7.0), [0.0, 5.0])  # full: it turns back at y = 3


def _arcs(step=0.5, turn=(0.0, 45.0, -45.0)):
    """A stand-in AWAF: primitive p walks a chord of ``step`` m turning the heading by turn[p] deg."""
    def batch(p, z):
        n = len(z)
        t = np.radians(turn[p])
        return ArcBatch(np.asarray(z, float), np.full(n, t), np.full(n, step), np.full(n, t / 2), np.ones(n, bool))
    return SimpleNamespace(batch=batch, box=SimpleNamespace(center=(0.0, 0.0), radius=0.05))


def _search(env, t0=0.0, dwell=1, root=-1, run=0, strides=4):
    space = env.inflated_by(0.1, "test")
    cfg = HorizonConfig(strides=strides)
    return horizon_plan(space, _arcs(), env.start_pose, np.zeros(2), t0, predict(env, t0, env.start), 0.4,
                        (1.0, 1.0, 1.0), cost_to_go(space, 0.1), cfg, dwell, root, run)


def test_an_open_room_is_crossed_straight():
    plan = _search(_scene(center=(5.0, -4.2)))
    assert plan.free and list(plan.primitives) == [0, 0, 0, 0]


def test_a_mover_on_a_collision_course_forces_another_first_stride():
    """A mover walking west along y = 0 towards the robot: straight on meets it within the
    horizon, so the first stride turns away."""
    calm = _search(_scene(center=(5.0, -4.2)))
    env = _scene({"type": "velocity", "velocity": [-1.0, 0.0]}, center=(4.5, 0.0))
    plan = _search(env)
    assert calm.primitives[0] == 0 and plan.primitives[0] != 0 and plan.free
    assert plan.clearance >= 0


def test_the_search_keeps_the_dwell_time():
    """With N_d = 3 and one stride of R2 walked, no sequence switches before two more strides of R2."""
    env = _scene({"type": "velocity", "velocity": [-1.0, 0.0]}, center=(4.5, 0.0))
    for root_run in (1, 2, 3):
        plan = _search(env, dwell=3, root=1, run=root_run, strides=5)
        prims = [1] * root_run + list(plan.primitives)
        cuts = np.flatnonzero(np.diff(prims)) + 1
        runs = np.diff(np.concatenate([[0], cuts, [len(prims)]]))
        assert len(runs) == 1 or runs[:-1].min() >= 3, prims


@pytest.mark.parametrize("motion,field", [
    ({"type": "waypoints", "points": [[0.0, 4.0]], "speed": 0.5}, "points"),
    ({"type": "waypoints", "points": [[1.0, 4.0], [1.0, 4.0]], "speed": 0.5}, "points"),
    ({"type": "velocity", "velocity": [float("nan"), 0.0]}, "velocity"),
    ({"type": "pedestrian", "speed": -0.5}, "speed"),
    ({"type": "pedestrian", "speed": 50.0}, "speed"),
    ({"type": "teleport"}, "type"),
    ({"type": "velocity", "velocity": [0.1, 0.0], "speed_range": [0.5, 0.2]}, "speed_range"),
    ({"type": "velocity", "velocity": [0.1, 0.0], "warp": 1}, "warp"),
    ("fast", "motion"),
], ids=["one_waypoint", "waypoints_at_one_place", "nan_velocity", "negative_speed", "50_mps", "unknown_type",
        "range_backwards", "unknown_key", "not_a_table"])
def test_bad_motion_data_names_the_field(motion, field):
    with pytest.raises(ConfigError, match=field):
        _scene(motion)


def test_a_mover_that_starts_on_the_robot_is_refused():
    with pytest.raises(ConfigError, match="starts on the robot"):
        _scene({"type": "velocity", "velocity": [1.0, 0.0]}, center=(0.3, 0.0))
    _scene({"type": "velocity", "velocity": [1.0, 0.0]}, center=(9.8, 0.2))  # over the goal is allowed: it moves on


def test_movers_travel_as_their_tables(tmp_path):
    """An environment with movers pickles small (the paths are sampled where they are used) and
    round-trips through its dict."""
    import pickle
    env = _scene({"type": "pedestrian", "speed": 0.4, "seed": 2})
    env.obstacles[0].motion.offset(5.0)
    assert len(pickle.dumps(env)) < 20_000
    back = Environment.from_dict(env.to_dict())
    assert np.array_equal(back.obstacles[0].motion.offset(5.0), env.obstacles[0].motion.offset(5.0))
    assert dataclasses.replace(env, robot_radius=0.35).obstacles[0].motion is env.obstacles[0].motion
