"""Bezier pieces: degree elevation and de Casteljau's cut give the same curves, and h_s is a
Bezier polynomial of the gait's degree (``control.bezier``, ``control.gait.turn_coefficients``)."""

import numpy as np
import pytest

from driftless.control.bezier import bezier_np, elevate, subdivide
from driftless.control.gait import path_terms, turn_coefficients

RNG = np.random.default_rng(3)
ALPHA = RNG.normal(size=(7, 6))


@pytest.mark.parametrize("s", [0.0, 0.3, 0.9])
def test_the_cut_is_the_same_curve_on_the_rest(s):
    b = subdivide(ALPHA, s)
    for u in np.linspace(0, 1, 7):
        assert np.allclose(bezier_np(b, u), bezier_np(ALPHA, s + u * (1 - s)), atol=1e-14)
        assert np.allclose(bezier_np(b, u, 1), (1 - s) * bezier_np(ALPHA, s + u * (1 - s), 1), atol=1e-12)


def test_elevation_keeps_the_polynomial():
    e = elevate(ALPHA)
    assert e.shape == (7, 7)
    for u in np.linspace(0, 1, 9):
        assert np.allclose(bezier_np(e, u), bezier_np(ALPHA, u), atol=1e-14)


def test_the_turning_term_is_a_bezier_polynomial_of_the_gaits_degree():
    hs = RNG.normal(size=7)
    c = turn_coefficients(hs, 5)
    for th in np.linspace(-0.2, 0.2, 9):
        s = (th + 0.2) / 0.4
        want = path_terms(th, ALPHA, -0.2, 0.2, 0.0, np.zeros(7), np.zeros(7), hs, 0.0)[0]
        assert np.allclose(bezier_np(ALPHA + c, s), want, atol=1e-14)
    with pytest.raises(ValueError, match="degree 3"):
        turn_coefficients(hs, 3)
