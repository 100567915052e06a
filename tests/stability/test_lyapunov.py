"""Lyapunov matrices of the linearised stride maps and the geometry of their sub-level sets."""

import numpy as np
import pytest

from driftless.errors import DriftlessError
from driftless.stability.lyapunov import (bounding_box, ellipse_boundary, linear_decrease_ratio,
                                          lyapunov_matrix, lyapunov_value, sample_sublevel)

Z_STAR = np.array([2.2, 0.78])


def random_stable(rng, radius):
    """A random 2x2 matrix (generally non-normal) with the given spectral radius."""
    A = rng.normal(size=(2, 2))
    return radius * A / np.max(np.abs(np.linalg.eigvals(A)))


@pytest.mark.parametrize("seed", range(5))
def test_lyapunov_equation_solved_and_spd(seed):
    rng = np.random.default_rng(seed)
    J = random_stable(rng, 0.17 + 0.15 * seed)
    Q = np.eye(2)
    S = lyapunov_matrix(J)
    assert np.max(np.abs(J.T @ S @ J - S + Q)) < 1e-10
    assert np.allclose(S, S.T)
    assert np.min(np.linalg.eigvalsh(S)) >= 1.0 - 1e-12  # S = Q + J'SJ >= Q


def test_custom_Q():
    J = np.array([[0.1, 0.4], [0.0, -0.2]])
    Q = np.array([[2.0, 0.3], [0.3, 0.5]])
    S = lyapunov_matrix(J, Q)
    assert np.max(np.abs(J.T @ S @ J - S + Q)) < 1e-10


def test_unstable_jacobian_rejected():
    with pytest.raises(DriftlessError, match="spectral radius"):
        lyapunov_matrix(np.array([[1.01, 0.0], [0.0, 0.1]]))


def test_linear_decrease_ratio_is_max_over_directions():
    rng = np.random.default_rng(3)
    J = random_stable(rng, 0.4)
    S = lyapunov_matrix(J)
    ratio = linear_decrease_ratio(J, S)
    t = np.linspace(0, np.pi, 20001)
    D = np.stack([np.cos(t), np.sin(t)], -1)
    sampled = lyapunov_value(D @ J.T, 0 * Z_STAR, S) / lyapunov_value(D, 0 * Z_STAR, S)
    assert np.max(sampled) <= ratio * (1 + 1e-12)
    assert np.max(sampled) == pytest.approx(ratio, rel=1e-6)
    assert ratio == pytest.approx(1 - 1 / np.max(np.linalg.eigvalsh(S)), rel=1e-10)  # Q = I
    assert ratio >= np.max(np.abs(np.linalg.eigvals(J))) ** 2 - 1e-12


def test_value_vectorised_and_nan():
    S = np.array([[2.0, 0.5], [0.5, 1.0]])
    Z = np.array([Z_STAR, Z_STAR + [0.1, 0.0], [np.nan, 0.0]])
    V = lyapunov_value(Z, Z_STAR, S)
    assert V.shape == (3,)
    assert V[0] == 0.0 and V[1] == pytest.approx(0.02) and np.isnan(V[2])


def test_sublevel_geometry():
    S = np.array([[3.0, -0.8], [-0.8, 1.2]])
    level = 0.004
    B = ellipse_boundary(Z_STAR, S, level, 500)
    assert np.allclose(lyapunov_value(B, Z_STAR, S), level, rtol=1e-12)
    Z = sample_sublevel(Z_STAR, S, level, 5000, np.random.default_rng(0))
    assert np.all(lyapunov_value(Z, Z_STAR, S) <= level * (1 + 1e-12))
    lo, hi = bounding_box(Z_STAR, S, level)
    dense = ellipse_boundary(Z_STAR, S, level, 200000)
    assert np.allclose(dense.min(axis=0), lo, atol=1e-9) and np.allclose(dense.max(axis=0), hi, atol=1e-9)
