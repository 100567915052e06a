import copy

import numpy as np
import pytest

from driftless.errors import ConfigError
from driftless.planning.environment import Environment, load_environment

from .conftest import SHIPPED

BASE = {
    "name": "test",
    "bounds": [-10.0, 10.0, -10.0, 10.0],
    "robot_radius": 0.3,
    "start": {"x": -8.0, "y": 0.0, "heading_deg": 0.0},
    "goal": {"x": 8.0, "y": 0.0, "tolerance": 0.5},
    "obstacles": [
        {"type": "polygon", "points": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]},
        {"type": "circle", "center": [5.0, 5.0], "radius": 1.0},
        # a thin wall
        {"type": "polygon", "points": [[-4.1, -5.0], [-3.9, -5.0], [-3.9, 5.0], [-4.1, 5.0]]},
    ],
}


@pytest.fixture
def env() -> Environment:
    return Environment.from_dict(BASE)


@pytest.mark.parametrize("xy, free", [
    ((0.5, 0.5), False),    # inside the square
    ((1.2, 0.5), False),    # 0.2 m from its edge: inside the inflation
    ((1.35, 0.5), True),    # 0.35 m from its edge
    ((1.2, 1.2), False),    # 0.28 m from its corner
    ((1.25, 1.25), True),   # 0.35 m from its corner: the inflation is rounded
    ((6.25, 5.0), False),   # 1.25 m from the circle's centre (1.0 + 0.3 inflated)
    ((6.35, 5.0), True),
    ((5.9, 5.9), False),    # 1.27 m from the centre
    ((6.0, 6.0), True),     # 1.41 m from the centre
    ((-9.8, 0.0), False),   # within robot_radius of the bounds
    ((-9.65, 0.0), True),
    ((11.0, 0.0), False),   # outside the bounds
])
def test_point_free(env, xy, free):
    assert env.point_free(*xy) is free


def test_points_free_is_vectorised(env):
    pts = np.array([[0.5, 0.5], [1.35, 0.5], [6.25, 5.0], [6.0, 6.0]])
    assert env.points_free(pts).tolist() == [False, True, False, True]


def test_segment_through_thin_wall_is_blocked(env):
    p, q = (-5.0, 0.0), (-3.0, 0.0)
    assert env.point_free(*p) and env.point_free(*q)
    assert not env.segment_free(p, q)
    assert env.segment_free((-5.0, 6.0), (-3.0, 6.0))  # above the wall's end (5.0 + 0.3)
    assert not env.segment_free((-5.0, 5.2), (-3.0, 5.2))  # through its inflated end
    assert not env.segment_free((8.0, 0.0), (10.5, 0.0))  # leaves the bounds


def test_segments_free_matches_scalar(env):
    rng = np.random.default_rng(1)
    p = rng.uniform(-10, 10, (200, 2))
    q = p + rng.uniform(-2, 2, (200, 2))
    many = env.segments_free(p, q)
    assert many.tolist() == [env.segment_free(a, b) for a, b in zip(p, q)]
    assert 0 < many.sum() < len(many)
    assert env.segments_free(p[0], q).tolist() == [env.segment_free(p[0], b) for b in q]


def test_segment_clearance_is_the_distance_beyond_the_robot_radius(env):
    """Known distances: 0.5 m from the circle (clearance 0.2), inside the margin (< 0), ends
    inside an obstacle or past a wall rank by their depth; free segments score >= 0 exactly when
    segments_free says so."""
    p = np.array([[5.0, 6.5], [5.0, 6.5], [5.0, 6.5], [5.0, 5.5], [9.5, 0.0], [9.5, 0.0]])
    q = np.array([[7.0, 6.5], [5.0, 6.1], [5.0, 5.8], [5.0, 5.0], [9.9, 0.0], [10.4, 0.0]])
    c = env.segments_clearance(p, q)
    # the horizontal segment's nearest point to the circle is (5, 6.5): 0.5 m from its edge
    assert c[0] == pytest.approx(0.2, abs=1e-3) and c[1] == pytest.approx(-0.2, abs=1e-3)
    assert c[2] == pytest.approx(-0.3 - 0.2, abs=1e-3)  # its end 0.2 m inside the circle
    assert c[3] == pytest.approx(-0.3 - 1.0, abs=1e-3)  # its end at the centre: deeper, ranks lower
    assert c[4] == pytest.approx(0.1 - 0.3, abs=1e-9) and c[5] == pytest.approx(-0.3 - 0.4, abs=1e-9)  # a wall
    rng = np.random.default_rng(2)
    a = rng.uniform(-10, 10, (300, 2))
    b = a + rng.uniform(-2, 2, (300, 2))
    assert ((env.segments_clearance(a, b) >= 0) == env.segments_free(a, b)).mean() > 0.99  # up to the rounding


def test_sample_free_points_are_free(env):
    pts = env.sample_free(np.random.default_rng(0), 500)
    assert pts.shape == (500, 2) and env.points_free(pts).all()


def test_to_dict_round_trip(env):
    again = Environment.from_dict(env.to_dict())
    assert again == env and again.to_dict() == env.to_dict()
    assert np.allclose(env.start_pose, [-8.0, 0.0, 0.0])


def _broken(edit):
    data = copy.deepcopy(BASE)
    edit(data)
    return data


def _set(path, value):
    def edit(data):
        *head, last = path
        t = data
        for k in head:
            t = t[k]
        t[last] = value
    return edit


def _delete(path):
    def edit(data):
        *head, last = path
        t = data
        for k in head:
            t = t[k]
        del t[last]
    return edit


BAD = {
    "missing goal": (_delete(["goal"]), "goal", "missing key"),
    "missing heading": (_delete(["start", "heading_deg"]), "start.heading_deg", "missing key"),
    "missing radius": (_delete(["obstacles", 1, "radius"]), "obstacles[1].radius", "missing key"),
    "missing type": (_delete(["obstacles", 0, "type"]), "obstacles[0].type", "missing key"),
    "unknown key": (_set(["goal", "tol"], 1.0), "goal.tol", "unknown key"),
    "start outside bounds": (_set(["start", "x"], -12.0), "start", "outside the bounds"),
    "goal outside bounds": (_set(["goal", "y"], 10.0), "goal", "outside the bounds"),
    "start in obstacle": (_set(["start"], {"x": 0.5, "y": 0.5, "heading_deg": 0.0}), "start",
                          r"inside obstacles\[0\]"),
    "goal in inflation": (_set(["goal"], {"x": 6.2, "y": 5.0, "tolerance": 0.5}), "goal",
                          r"inside obstacles\[1\] inflated"),
    "two points": (_set(["obstacles", 0, "points"], [[0.0, 0.0], [1.0, 1.0]]), "obstacles[0].points",
                   "at least 3 points"),
    "zero area": (_set(["obstacles", 0, "points"], [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]),
                  "obstacles[0].points", "zero area"),
    "bow tie": (_set(["obstacles", 0, "points"], [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]),
                "obstacles[0].points", "self-intersecting"),
    "bad point": (_set(["obstacles", 0, "points"], [[0.0, 0.0], [1.0], [1.0, 0.0]]),
                  "obstacles[0].points", "2 numbers"),
    "unknown type": (_set(["obstacles", 1, "type"], "square"), "obstacles[1].type",
                     "unknown obstacle type"),
    "zero tolerance": (_set(["goal", "tolerance"], 0.0), "goal.tolerance", r"must lie in \(0, "),
    "negative tolerance": (_set(["goal", "tolerance"], -1.0), "goal.tolerance", r"must lie in \(0, "),
    "zero robot radius": (_set(["robot_radius"], 0.0), "robot_radius", r"must lie in \(0, "),
    "negative circle radius": (_set(["obstacles", 1, "radius"], -1.0), "obstacles[1].radius",
                               r"must lie in \(0, "),
    "far start": (_set(["start", "x"], 1e15), "start.x", r"must lie in \[-1e\+06, 1e\+06\]"),
    "far obstacle": (_set(["obstacles", 0, "points"], [[0.0, 0.0], [1e7, 0.0], [0.0, 1.0]]),
                     "obstacles[0].points", "must lie in"),
    "runaway heading": (_set(["start", "heading_deg"], 1e17), "start.heading_deg", "must lie in"),
    "empty name": (_set(["name"], ""), "name", "printable name"),
    "nan bound": (_set(["bounds"], [-10.0, float("nan"), -10.0, 10.0]), "bounds", "finite"),
    "xmin >= xmax": (_set(["bounds"], [10.0, 10.0, -10.0, 10.0]), "bounds", "xmin < xmax"),
    "ymin >= ymax": (_set(["bounds"], [-10.0, 10.0, 10.0, -10.0]), "bounds", "ymin < ymax"),
    "three bounds": (_set(["bounds"], [-10.0, 10.0, -10.0]), "bounds", "4 numbers"),
    "text number": (_set(["start", "y"], "0"), "start.y", "number"),
}


def test_headings_are_reduced_to_a_half_turn_either_side():
    """A heading of 270 deg is -90 deg; one within (-180, 180] is kept exactly."""
    for given, kept in ((270.0, -90.0), (-90.0, -90.0), (180.0, 180.0), (-180.0, 180.0), (-530.0, -170.0),
                        (3600.0 + 45.0, 45.0)):
        assert Environment.from_dict(_broken(_set(["start", "heading_deg"], given))).heading_deg == kept


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_environment_names_the_problem(case):
    edit, field, message = BAD[case]
    with pytest.raises(ConfigError, match=message) as info:
        Environment.from_dict(_broken(edit))
    assert info.value.field == field
    assert str(info.value).startswith(field)


def test_load_environment_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\nbounds = [0.0, 1.0, 0.0, 1.0]\nrobot_radius = 0.1\n'
                    '[start]\nx = 0.5\ny = 0.5\nheading_deg = 0.0\n')
    with pytest.raises(ConfigError, match=r"bad\.toml: goal: missing key"):
        load_environment(path)
    with pytest.raises(ConfigError, match="no such file"):
        load_environment(tmp_path / "absent.toml")


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_environments_load(env_dir, name):
    env = load_environment(env_dir / f"{name}.toml")
    assert env.name == name
    assert len(env.obstacles) >= 5
    assert {type(o).__name__ for o in env.obstacles} == {"PolygonObstacle", "CircleObstacle"}


def test_fig5_matches_the_paper(env_dir):
    env = load_environment(env_dir / "fig5.toml")
    assert env.start == (0.0, 0.0) and env.heading_deg == -90.0
    assert env.goal == (25.0, 22.0) and env.tolerance == 0.5
    assert len(env.obstacles) >= 8
    assert not env.segment_free(env.start, env.goal)  # the straight line is blocked
