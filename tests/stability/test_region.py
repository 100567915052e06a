"""Region estimate of (12): SOS level on the polynomial model, then the re-check on the true map."""

import numpy as np
import pytest

from driftless.stability.lyapunov import (linear_decrease_ratio, lyapunov_matrix, lyapunov_value,
                                          sample_sublevel)
from driftless.stability.region import decrease_ratio, estimate_region

Z_STAR = np.array([2.2, 0.78])
A, B = 0.15, 0.1
J = np.diag([A, B])
S = lyapunov_matrix(J)
EPS = 0.25
SETTINGS = dict(degree=3, fit_radius=0.1, n_fit=2000, n_check=4000, bisection_iters=10,
                check_rounds=20, check_shrink=0.9)


def estimate(rho, J=J, S=S, eps=EPS, seed=0, **kw):
    return estimate_region(rho, Z_STAR, J, S, eps, rng=np.random.default_rng(seed), **{**SETTINGS, **kw})


def linear(J):
    return lambda Z: Z_STAR + (Z - Z_STAR) @ J.T


def test_linear_map_certified_up_to_the_cap():
    Jn = np.array([[0.15, 0.3], [-0.02, 0.1]])  # non-normal
    Sn = lyapunov_matrix(Jn)
    ratio = linear_decrease_ratio(Jn, Sn)
    eps = ratio + 0.1 * (1 - ratio)
    for radius in (0.1, 1.0):
        est = estimate(linear(Jn), Jn, Sn, eps, fit_radius=radius)
        assert est.cap == pytest.approx(np.min(np.linalg.eigvalsh(Sn)) * radius**2)
        assert est.c_sos == est.cap and est.c == est.cap
        # the sampled decrease ratio never exceeds the analytic one and comes close to it
        assert est.max_ratio <= ratio * (1 + 1e-9)
        assert est.max_ratio > ratio * 0.999


def cubic_map(g):
    """rho = z* + J dz + (g dz1^3, 0): (12) holds on {V <= c} iff c <= S11 (sqrt(eps) - A) / g."""
    def rho(Z):
        D = Z - Z_STAR
        return Z_STAR + D @ J.T + np.stack([g * D[:, 0] ** 3, 0 * D[:, 0]], -1)
    return rho


def test_cubic_map_level_below_analytic_bound():
    g = 140.0
    c_star = S[0, 0] * (np.sqrt(EPS) - A) / g
    assert c_star < 0.5 * np.min(np.linalg.eigvalsh(S)) * 0.1**2  # bound well inside the cap
    rho = cubic_map(g)
    est = estimate(rho)
    assert est.c <= est.c_sos <= c_star
    assert est.c_sos > 0.98 * c_star  # the S-procedure is nearly tight here
    Z = sample_sublevel(Z_STAR, S, est.c, 50000, np.random.default_rng(7))
    assert np.max(decrease_ratio(rho, Z, Z_STAR, S)) <= EPS
    # just beyond the analytic bound (12) fails: the bound is real
    Z = sample_sublevel(Z_STAR, S, 1.05 * c_star, 50000, np.random.default_rng(8))
    assert np.max(decrease_ratio(rho, Z, Z_STAR, S)) > EPS


def test_epsilon_closer_to_linear_rate_shrinks_the_level():
    rho = cubic_map(140.0)
    assert estimate(rho, eps=0.05).c_sos < estimate(rho, eps=0.25).c_sos


def test_sharp_bump_missed_by_the_model_is_caught_by_sampling():
    d0, w, h = np.array([0.05, 0.0]), 0.008, 0.05

    def rho(Z):
        D = Z - Z_STAR
        bump = h * np.exp(-np.sum((D - d0) ** 2, axis=1) / w**2)
        return Z_STAR + D @ J.T + np.stack([bump, 0 * bump], -1)

    est = estimate(rho)
    v_bump = lyapunov_value(Z_STAR + d0, Z_STAR, S)[0]
    assert est.fit_rms > 1e-3
    assert est.c_sos > v_bump  # the SOS program on the cubic model does not see the bump
    assert est.c < v_bump  # the re-check on the true map does
    Z = sample_sublevel(Z_STAR, S, est.c, 100000, np.random.default_rng(9))
    assert np.max(decrease_ratio(rho, Z, Z_STAR, S)) <= EPS
    assert est.max_ratio <= EPS


def test_map_failing_outside_a_half_plane_limits_the_level():
    def rho(Z):
        out = linear(J)(Z)
        out[Z[:, 1] > Z_STAR[1] + 0.04] = np.nan
        return out

    est = estimate(rho)
    assert est.c < S[1, 1] * 0.04**2 * (1 + 1e-9)  # {V <= c} stays where the map is defined
    Z = sample_sublevel(Z_STAR, S, est.c, 20000, np.random.default_rng(3))
    assert np.all(np.isfinite(rho(Z)))


def test_no_level_when_the_map_diverges_everywhere():
    est = estimate(lambda Z: Z_STAR + 2.0 * (Z - Z_STAR), J=J)  # Jacobian claims stability, map is not
    assert est.c == 0.0
