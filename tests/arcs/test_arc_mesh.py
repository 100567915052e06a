"""The mesh of B_R (19) and evaluation of the exact map (17) on it."""

import json

import numpy as np
import pytest

from driftless.arc import ArcBatch
from driftless.arcs.box import Box
from driftless.arcs.mesh import Mesh, MeshValues, evaluate_mesh, sample_mesh
from driftless.arcs.synthetic import AnalyticArcs
from driftless.errors import ConfigError, DriftlessError

BOX = Box((2.2, 0.78), 0.05)


def test_nodes_cover_the_box_and_check_points_are_cell_centres():
    m = Mesh(BOX)
    assert m.nodes.shape == (400, 2) and m.check.shape == (361, 2)
    assert np.allclose(m.nodes.min(axis=0), [2.15, 0.73]) and np.allclose(m.nodes.max(axis=0), [2.25, 0.83])
    assert BOX.contains(m.nodes).all() and BOX.contains(m.check).all()
    # every check point is the centre of the 4 nodes around it, and none is a node
    h = 0.1 / 19
    d = np.abs(m.check[:, None, :] - m.nodes[None, :, :]).max(axis=2)
    assert np.allclose(np.sort(d, axis=1)[:, :4], h / 2) and d.min() > h / 4


def test_mesh_rejects_bad_n():
    with pytest.raises(ConfigError, match="mesh_n"):
        Mesh(BOX, 1)


class CountingMap:
    def __init__(self):
        self.calls = []
        self.inner = AnalyticArcs()

    def __call__(self, p, Z):
        self.calls.append((p, len(Z)))
        return self.inner(p, Z)


def test_evaluate_mesh_calls_each_primitive_on_all_nodes():
    exact, nodes = CountingMap(), Mesh(BOX).nodes
    out = evaluate_mesh(exact, 3, nodes, progress=False)
    assert len(out) == 3
    for p in range(3):
        assert sum(n for q, n in exact.calls if q == p) == 400
        ref = AnalyticArcs()(p, nodes)
        assert np.array_equal(out[p].z_next, ref.z_next) and np.array_equal(out[p].dq1, ref.dq1)


def test_progress_bar_per_primitive(capsys):
    evaluate_mesh(AnalyticArcs(), 2, Mesh(BOX, 4).nodes, progress=True)
    err = capsys.readouterr().err
    assert "mesh R1/R2" in err


def test_wrong_output_length_is_an_error():
    def bad(p, Z):
        n = len(Z) + 1
        return ArcBatch(np.zeros((n, 2)), np.zeros(n), np.zeros(n), np.zeros(n), np.ones(n, bool))
    with pytest.raises(DriftlessError, match="wrong length"):
        evaluate_mesh(bad, 1, Mesh(BOX, 3).nodes, progress=False)


def test_sample_mesh_splits_nodes_and_check_points_and_round_trips():
    mesh = Mesh(BOX, 5)
    mv = sample_mesh(AnalyticArcs(), mesh, ("R1", "R2", "R3"), progress=False)
    assert len(mv.nodes[0].l) == 25 and len(mv.check[2].l) == 16
    assert np.array_equal(mv.check[1].l, AnalyticArcs()(1, mesh.check).l)
    back = MeshValues.from_dict(json.loads(json.dumps(mv.to_dict())))
    assert back.mesh == mesh and back.primitives == mv.primitives
    assert np.array_equal(back.nodes[2].z_next, mv.nodes[2].z_next) and back.check[0].ok.dtype == bool
    bad = mv.to_dict()
    bad["nodes"][0]["l"] = bad["nodes"][0]["l"][:-1]
    with pytest.raises(ConfigError, match="mesh values"):
        MeshValues.from_dict(bad)
