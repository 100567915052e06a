"""Theorem 1 quantities: omega_p, mu, N_d of (13), the sets N, M_p, M-bar, M-underbar and B_R (19)."""

import math

import numpy as np
import pytest

from driftless.stability.dwell import dwell_bound, dwell_time, mu
from driftless.stability.lyapunov import ellipse_boundary, lyapunov_matrix, sample_sublevel
from driftless.stability.sets import (in_box, in_intersection, in_union, max_on_ellipse, omega,
                                      required_radius, sublevel_values, union_contained)

Z_STARS = [np.array([2.20, 0.78]), np.array([2.215, 0.79]), np.array([2.19, 0.785])]
SS = [lyapunov_matrix(J) for J in (np.array([[0.17, 0.3], [0.0, 0.05]]),
                                   np.array([[0.1, 0.0], [0.2, 0.15]]),
                                   np.array([[-0.1, 0.05], [0.05, 0.16]]))]
LEVELS_D = np.array([0.008, 0.009, 0.0085])
KAPPA = 0.0002


def grid(lo, hi, n):
    x, y = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    return np.stack([x.ravel(), y.ravel()], -1)


def test_max_on_ellipse_matches_dense_boundary():
    for p in range(3):
        for q in range(3):
            exact = max_on_ellipse(Z_STARS[p], SS[p], Z_STARS[q], SS[q], KAPPA)
            B = ellipse_boundary(Z_STARS[q], SS[q], KAPPA, 200000)
            dense = np.max(sublevel_values(B, [Z_STARS[p]], [SS[p]]))
            assert dense <= exact * (1 + 1e-12)
            assert exact == pytest.approx(dense, rel=1e-9)


def test_omega_is_max_over_N_and_at_least_kappa():
    om = omega(KAPPA, Z_STARS, SS)
    assert np.all(om >= KAPPA)
    rng = np.random.default_rng(0)
    Z = np.vstack([sample_sublevel(z, S, KAPPA, 4000, rng) for z, S in zip(Z_STARS, SS)])
    V = sublevel_values(Z, Z_STARS, SS)
    assert np.all(np.max(V, axis=1) <= om * (1 + 1e-12))
    assert np.allclose(np.max(V, axis=1), om, rtol=1e-3)  # samples include boundary points
    # a single primitive: omega = kappa exactly
    assert omega(KAPPA, Z_STARS[:1], SS[:1])[0] == pytest.approx(KAPPA, rel=1e-12)


def test_set_inclusions_N_in_Mbar_in_box():
    om = omega(KAPPA, Z_STARS, SS)
    rng = np.random.default_rng(1)
    N = np.vstack([sample_sublevel(z, S, KAPPA, 2000, rng) for z, S in zip(Z_STARS, SS)])
    assert np.all(in_union(N, Z_STARS, SS, np.full(3, KAPPA)))
    assert np.all(in_union(N, Z_STARS, SS, om))  # N(kappa) in M-bar(kappa)
    z_bar = np.mean(Z_STARS, axis=0)
    R = required_radius(Z_STARS, SS, om, z_bar)
    M = np.vstack([ellipse_boundary(z, S, w, 100000) for z, S, w in zip(Z_STARS, SS, om)])
    assert np.all(in_box(M, z_bar, R * (1 + 1e-12)))  # M-bar in B_R
    assert not np.all(in_box(M, z_bar, R * (1 - 1e-6)))  # and R is the smallest such
    # every fixed point lies in M-underbar (so it is non-empty)
    assert np.all(in_intersection(np.array(Z_STARS), Z_STARS, SS, om))


def test_union_contained_in_domain():
    om = omega(KAPPA, Z_STARS, SS)
    assert union_contained(Z_STARS, SS, om, LEVELS_D)
    assert not union_contained(Z_STARS, SS, om, np.array([0.008, 0.009, 1.1 * KAPPA]))


def test_mu_matches_brute_force_grid():
    m = mu(KAPPA, Z_STARS, SS, LEVELS_D, 20000, np.random.default_rng(0))
    lo = np.min([z for z in Z_STARS], axis=0) - 0.1
    Z = grid(lo, lo + 0.2 + 0.03, 700)
    V = sublevel_values(Z, Z_STARS, SS)
    keep = np.all((V <= LEVELS_D[:, None]) & (V > KAPPA), axis=0)
    Vk = V[:, keep]
    brute = max(np.max(Vk[i] / Vk[j]) for i in range(3) for j in range(3) if i != j)
    assert m >= brute * (1 - 1e-9)
    assert m == pytest.approx(brute, rel=2e-2)
    assert m > 1


def test_mu_trivial_cases():
    assert mu(KAPPA, Z_STARS[:1], SS[:1], LEVELS_D[:1], 100, np.random.default_rng(0)) == 1.0
    far = [Z_STARS[0], Z_STARS[0] + 1.0]
    assert mu(KAPPA, far, SS[:2], LEVELS_D[:2], 100, np.random.default_rng(0)) == 1.0  # D empty


def test_dwell_time_formula_13():
    om = np.array([0.002, 0.005, 0.004])
    b = dwell_bound(12.0, om, 0.3)
    assert b == pytest.approx(math.log(12.0 * 0.005 / 0.002) / math.log(1 / 0.3))
    assert dwell_time(b) == math.ceil(b) and dwell_time(b) >= b
    assert dwell_time(0.0) == 1 and dwell_time(0.2) == 1 and dwell_time(1.0) == 1
    assert dwell_time(1.0000001) == 2


def test_dwell_bound_decreases_as_kappa_grows():
    """Smaller kappa: tighter M-bar but longer dwell (paper, Section IV-C); mu is monotone always,
    the full bound here where the primitives share S (then omega_max/omega_min = 1 for P = 2)."""
    kappas = [2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3]
    mus = [mu(k, Z_STARS, SS, LEVELS_D, 5000, np.random.default_rng(0)) for k in kappas]
    assert all(a >= b * (1 - 1e-9) for a, b in zip(mus, mus[1:]))
    zs, Ss = Z_STARS[:2], [SS[0], SS[0]]
    bounds = []
    for k in kappas:
        om = omega(k, zs, Ss)
        assert om[0] == pytest.approx(om[1], rel=1e-9)
        bounds.append(dwell_bound(mu(k, zs, Ss, LEVELS_D[:2], 5000, np.random.default_rng(0)), om, 0.3))
    assert all(a > b for a, b in zip(bounds, bounds[1:]))
    sizes = [required_radius(zs, Ss, omega(k, zs, Ss), np.mean(zs, axis=0)) for k in kappas]
    assert all(a < b for a, b in zip(sizes, sizes[1:]))
