"""Bivariate polynomial algebra, the polynomial model of a map, and the SOS constraints."""

import cvxpy as cp
import numpy as np

from driftless.stability.polynomial import (eval_monomials, fit_polynomial_model,
                                            monomial_exponents, poly_mul, quadratic_form,
                                            sample_disk)
from driftless.stability.sos import is_feasible, sos_constraints

Z_STAR = np.array([2.2, 0.78])
J = np.array([[0.15, 0.05], [-0.03, 0.02]])


def evaluate(p, X):
    exps = list(p)
    return eval_monomials(X, exps) @ np.array([p[e] for e in exps])


def test_monomial_basis():
    exps = monomial_exponents(3)
    assert len(exps) == 10 and len(set(exps)) == 10
    assert monomial_exponents(3, 2) == [(2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3)]


def test_products_and_quadratic_form_evaluate_correctly():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, 2))
    f = [{(1, 0): 0.3, (0, 2): -1.0, (2, 1): 0.5}, {(0, 1): 2.0, (3, 0): 0.1}]
    S = np.array([[2.0, 0.4], [0.4, 1.0]])
    F = np.stack([evaluate(f[0], X), evaluate(f[1], X)], -1)
    assert np.allclose(evaluate(poly_mul(f[0], f[1]), X), F[:, 0] * F[:, 1])
    assert np.allclose(evaluate(quadratic_form(S, f), X), np.einsum("ni,ij,nj->n", F, S, F))


def test_fit_reproduces_a_cubic_map_and_pins_jacobian():
    def rho(Z):
        D = Z - Z_STAR
        return Z_STAR + D @ J.T + np.stack([3 * D[:, 0] ** 2 * D[:, 1], -2 * D[:, 1] ** 3 + D[:, 0] ** 2], -1)

    rng = np.random.default_rng(1)
    Z = sample_disk(Z_STAR, 0.1, 300, rng)
    R = rho(Z)
    R[:20] = np.nan  # failed evaluations are dropped
    model = fit_polynomial_model(Z, R, Z_STAR, J, 0.1, 3)
    assert model.n_used == 280
    assert model.rms < 1e-14
    assert np.allclose(model.coef[:, :2], J)
    Zt = sample_disk(Z_STAR, 0.1, 100, rng)
    assert np.allclose(model(Zt), rho(Zt), atol=1e-14)


def test_fit_residual_reported_for_non_polynomial_map():
    rng = np.random.default_rng(2)
    Z = sample_disk(Z_STAR, 0.1, 500, rng)
    R = Z_STAR + (Z - Z_STAR) @ J.T + 0.01 * np.sin(200 * (Z - Z_STAR))
    assert fit_polynomial_model(Z, R, Z_STAR, J, 0.1, 3).rms > 1e-3


def _solve_sos(p, basis):
    return is_feasible(cp.Problem(cp.Minimize(0), sos_constraints(p, basis)))


def test_sos_accepts_a_sum_of_squares():
    # (x1^2 - 2 x1 x2)^2 + (x2 + x1 x2)^2 + x1^2
    a = {(2, 0): 1.0, (1, 1): -2.0}
    b = {(0, 1): 1.0, (1, 1): 1.0}
    p = {}
    for q in (poly_mul(a, a), poly_mul(b, b), {(2, 0): 1.0}):
        for e, c in q.items():
            p[e] = p.get(e, 0.0) + c
    assert _solve_sos(p, monomial_exponents(2, 1))


def test_sos_rejects_indefinite_and_motzkin():
    assert not _solve_sos({(2, 0): 1.0, (0, 2): -1.0}, monomial_exponents(1, 1))
    # Motzkin polynomial: non-negative but not a sum of squares.
    motzkin = {(4, 2): 1.0, (2, 4): 1.0, (2, 2): -3.0, (0, 0): 1.0}
    assert not _solve_sos(motzkin, monomial_exponents(3))
    # without its -3 x1^2 x2^2 term it is a sum of squares of monomials
    assert _solve_sos({**motzkin, (2, 2): 0.0}, monomial_exponents(3))


def test_sos_rejects_monomials_outside_the_basis():
    # x1^4 cannot be produced by a basis of degree-1 monomials
    assert not _solve_sos({(4, 0): 1.0, (2, 0): 1.0}, monomial_exponents(1, 1))
