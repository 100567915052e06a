"""The analytic stand-in map used by the tests: fixed points, stability, shape of the actions."""

import numpy as np

from driftless.arcs.synthetic import AnalyticArcs


def test_fixed_points_are_fixed_and_stable():
    exact = AnalyticArcs()
    for p, zs in enumerate(exact.fixed_points):
        arc = exact(p, np.array([zs]))
        assert np.allclose(arc.z_next, [zs], atol=1e-15)
        assert np.isclose(arc.dq1[0], exact.headings[p]) and np.isclose(arc.l[0], 0.68)
        h = 1e-6  # finite-difference Jacobian: spectral radius well below 1
        J = np.column_stack([(exact(p, np.array([zs]) + h * e).z_next[0] - zs) / h for e in np.eye(2)])
        assert max(abs(np.linalg.eigvals(J))) < 0.2


def test_falls_outside_the_fall_radius():
    arc = AnalyticArcs(fall_radius=0.01)(0, np.array([[2.2, 0.78], [2.22, 0.78]]))
    assert arc.ok.tolist() == [True, False]
