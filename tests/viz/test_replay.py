"""The 3D replay page's geometry (viz.replay): link orientations, extruded obstacles, the page."""

import json
import re

import numpy as np
import pytest

from driftless.viz.figure import format_length
from driftless.viz.replay import _extrusion, _y_to


def _rotate(q, v):
    """v turned by the unit quaternion q = (x, y, z, w)."""
    u, w = q[:3], q[3]
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)


@pytest.mark.parametrize("d", [[0, 1, 0], [0, -1, 0], [1, 0, 0], [0.3, -0.2, 0.9], [-1e-3, -1, 2e-3]])
def test_y_to_turns_the_cylinder_axis_onto_the_link(d):
    d = np.array(d, float)
    q = _y_to(d[None, :])[0]
    assert np.isclose(np.linalg.norm(q), 1.0)
    assert np.allclose(_rotate(q, np.array([0.0, 1.0, 0.0])), d / np.linalg.norm(d), atol=1e-12)


L_SHAPE = [(10.0, 20.5), (22.0, 20.5), (22.0, 25.0), (20.5, 25.0), (20.5, 22.0), (10.0, 22.0)]  # fig5's


@pytest.mark.parametrize("points", [L_SHAPE, L_SHAPE[::-1], [(7.0, 9.0), (13.0, 9.0), (10.0, 14.0)]],
                         ids=["L_ccw", "L_cw", "triangle"])
def test_extrusion_is_a_closed_prism_with_outward_faces(points):
    import shapely
    h = 0.6
    v, f = _extrusion(np.array(points), h)
    tri = v[f]
    # divergence theorem: a closed surface with outward normals encloses area x height
    volume = np.sum(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))) / 6
    assert np.isclose(volume, shapely.Polygon(points).area * h, rtol=1e-9)
    # closed: every edge is shared by exactly two faces, once in each direction
    edges = {}
    for a, b, c in f:
        for e in ((a, b), (b, c), (c, a)):
            edges[e] = edges.get(e, 0) + 1
    assert all(edges.get((b, a)) == 1 for (a, b) in edges) and set(edges.values()) == {1}


def test_format_length_units():
    assert format_length(2.573) == "2.57 m"
    assert format_length(0.0859) == "85.9 mm"
    assert format_length(3.9e-4) == "0.39 mm"
    assert format_length(1.33e-7) == "0.133 um"
    assert format_length(5.54e-10) == "0.554 nm"


def test_page_carries_its_scene_and_no_external_file(tmp_path):
    """A page from synthetic frames: the scene's commands are inlined, nothing is fetched."""
    from types import SimpleNamespace
    from driftless.viz.replay import replay_page
    from driftless.viz.walk import WalkFrames
    from driftless.walk import Push
    n = 5
    t = np.linspace(0, 1, n)
    sk = np.zeros((n, 6, 3))
    sk[:, 1, 2], sk[:, 2, 2], sk[:, 3, 2], sk[:, 4, 2] = 0.4, 0.8, 0.8, 0.4
    sk[:, 3, 1] = sk[:, 4, 1] = sk[:, 5, 1] = 0.2
    sk[:, :, 0] += t[:, None]
    torso = np.stack([sk[:, 2] + [0, 0.1, 0], sk[:, 2] + [0, 0.1, 0.5]], axis=1)
    w = WalkFrames(t, sk, torso, sk[:, 2], np.zeros(n, int), np.zeros(n, bool), 1, np.array([0.0, 1.0]),
                   np.array([2e-4]), np.array([1]))
    plan = SimpleNamespace(poses=np.array([[0, 0, 0], [1, 0, 0]], float), primitives=np.array([0]), strides=1)
    replan = SimpleNamespace(poses=np.array([[0.5, 0.1, 0.0], [1.0, 0.1, 0.0]]))
    ex = SimpleNamespace(replans=((1, replan),), pushes={0: Push(0, 0.5, (1.5, 0.0))}, mode="mujoco+replan",
                         executed_xy=np.array([[0.0, 0.0], [1.0, 0.0]]))
    html = replay_page(w, ex, plan, None, ["R1", "R2"])
    assert "<script src" not in html and "http://" not in re.sub(r"<script>.*?</script>", "", html, flags=re.S)
    info = json.loads(re.search(r"var INFO = (.*);", html).group(1))
    assert info["strides"] == [{"t0": 0.0, "t1": 1.0, "primitive": "R2", "drift": "0.2 mm", "push": "1.5 N s"}]
    assert info["engine"] == "MuJoCo's plant" and info["replans"] == 1 and info["pushes"] == 1
    scene = json.loads(re.search(r"^(\[\".*\"\])\.forEach", html, flags=re.M).group(1))
    assert len(scene) > 10  # the ground, grid, robot links, markers, the animation
