"""Bivariate polynomials and the polynomial model of a stride map (paper Section IV-C).

A polynomial in x = (x1, x2) is a dict {(i, j): coefficient} meaning sum c_ij x1^i x2^j; the
coefficients may be floats or cvxpy expressions (for SOS programs). The polynomial model of
rho_p used by the SOS program is fitted in shifted, scaled coordinates x = (z - z*_p) / r, where
r is the fit radius: f(x) = (rho_p(z* + r x) - z*) / r. Its constant term is pinned to 0 (z*_p is a
fixed point) and its linear term to the Jacobian J_p, so the model is exact to first order at z*_p
and the SOS decrease condition is feasible near z*_p; the terms of degree 2..d are fitted by least
squares on samples of the true map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Exponent = tuple[int, int]


def monomial_exponents(max_degree: int, min_degree: int = 0) -> list[Exponent]:
    """Exponents (i, j) of the bivariate monomials x1^i x2^j with min_degree <= i + j <= max_degree.

    Args:
        max_degree: largest total degree.
        min_degree: smallest total degree.

    Returns:
        List of (i, j), ordered by degree, then by decreasing i (empty if min_degree > max_degree).
    """
    return [(d - j, j) for d in range(min_degree, max_degree + 1) for j in range(d + 1)]


def eval_monomials(X, exps: list[Exponent]) -> np.ndarray:
    """The monomials x1^i x2^j at the rows of X.

    Args:
        X: points, (n, 2) or (2,).
        exps: exponents (i, j), m of them.

    Returns:
        Matrix (n, m) whose column k is x1^i_k x2^j_k.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    return np.stack([X[:, 0] ** i * X[:, 1] ** j for i, j in exps], axis=-1)


def poly_add(*polys: dict) -> dict:
    """Sum of polynomials.

    Args:
        *polys: polynomials {(i, j): coefficient}; coefficients floats or cvxpy expressions.

    Returns:
        The sum as a new dict (a monomial absent from every input is absent from it).
    """
    out: dict = {}
    for p in polys:
        for e, c in p.items():
            out[e] = out[e] + c if e in out else c
    return out


def poly_scale(p: dict, s) -> dict:
    """A polynomial times a scalar.

    Args:
        p: polynomial {(i, j): coefficient}.
        s: scalar (float, cvxpy Parameter or expression).

    Returns:
        The polynomial s p as a new dict.
    """
    return {e: s * c for e, c in p.items()}


def poly_mul(p: dict, q: dict) -> dict:
    """Product of two polynomials.

    Args:
        p: polynomial {(i, j): coefficient}.
        q: polynomial {(i, j): coefficient}.

    Returns:
        The product p q as a new dict.
    """
    out: dict = {}
    for (i1, j1), a in p.items():
        for (i2, j2), b in q.items():
            e = (i1 + i2, j1 + j2)
            out[e] = out[e] + a * b if e in out else a * b
    return out


def quadratic_form(S, f: list[dict]) -> dict:
    """The polynomial f(x)' S f(x) for a vector f = [f_1, f_2] of polynomials.

    Args:
        S: (2, 2) matrix (floats), e.g. a Lyapunov matrix S_p.
        f: two polynomials {(i, j): coefficient}.

    Returns:
        The polynomial f' S f (in the SOS program, W(f(x)) = V_p(rho~_p(z)) / r^2).
    """
    return poly_add(*(poly_scale(poly_mul(f[i], f[k]), float(S[i][k]))
                      for i in range(2) for k in range(2)))


@dataclass(frozen=True, eq=False)
class PolynomialModel:
    """Polynomial model rho~(z) of a stride map in scaled coordinates x = (z - z_star) / scale.

    Calling the model evaluates rho~ at states Z (n, 2) in rad/s and returns (n, 2) in rad/s.

    Args:
        z_star: fixed point z*_p, (2,), rad/s.
        scale: the fit radius r, rad/s.
        exps: exponents (i, j) of the monomials, degrees 1..degree (the linear ones first).
        coef: (2, m) coefficients of the monomials; the linear ones equal the Jacobian J_p.
        rms: root-mean-square error of the model on its fit samples, rad/s.
        n_used: number of samples where the true map was defined (non-NaN).
    """

    z_star: np.ndarray
    scale: float
    exps: tuple[Exponent, ...]
    coef: np.ndarray
    rms: float
    n_used: int

    def components(self) -> list[dict]:
        """The model's components as polynomials in the scaled coordinates x.

        Returns:
            Two dicts {(i, j): float}: f(x) = (rho~(z* + scale x) - z*) / scale.
        """
        return [{e: float(c) for e, c in zip(self.exps, row)} for row in self.coef]

    def __call__(self, Z) -> np.ndarray:
        X = (np.atleast_2d(np.asarray(Z, dtype=float)) - self.z_star) / self.scale
        return self.z_star + self.scale * eval_monomials(X, list(self.exps)) @ self.coef.T


def sample_disk(center, radius: float, n: int, rng) -> np.ndarray:
    """Points uniformly distributed in a Euclidean disk.

    Args:
        center: centre, (2,), rad/s.
        radius: radius, rad/s.
        n: number of points.
        rng: numpy Generator.

    Returns:
        Array (n, 2).
    """
    r = radius * np.sqrt(rng.uniform(size=n))
    t = rng.uniform(0.0, 2.0 * np.pi, size=n)
    return np.asarray(center, dtype=float) + r[:, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)


def fit_polynomial_model(Z, rho_Z, z_star, J, scale: float, degree: int) -> PolynomialModel:
    """Least-squares polynomial model of rho from samples Z -> rho_Z (rows with NaN are dropped).

    Constant term 0 and linear term J are imposed (fixed point and Jacobian known exactly); the
    coefficients of degrees 2..degree minimise the squared error at the samples.

    Args:
        Z: sample states, (n, 2), rad/s.
        rho_Z: the true map at them, (n, 2), rad/s; NaN rows (map undefined) are left out.
        z_star: fixed point z*_p, (2,), rad/s.
        J: Jacobian d rho_p/dz at z*_p, (2, 2).
        scale: fit radius r, rad/s (x = (z - z*) / r).
        degree: total degree of the model, >= 1.

    Returns:
        The PolynomialModel.

    Raises:
        ValueError: fewer usable samples than coefficients of degrees 2..degree.
    """
    z_star = np.asarray(z_star, dtype=float)
    J = np.asarray(J, dtype=float)
    Z = np.atleast_2d(np.asarray(Z, dtype=float))
    rho_Z = np.atleast_2d(np.asarray(rho_Z, dtype=float))
    ok = np.all(np.isfinite(rho_Z), axis=1) & np.all(np.isfinite(Z), axis=1)
    X = (Z[ok] - z_star) / scale
    Y = (rho_Z[ok] - z_star) / scale - X @ J.T
    lin = [(1, 0), (0, 1)]
    high = monomial_exponents(degree, 2)
    coef = J.copy()
    if high:
        if X.shape[0] < len(high):
            raise ValueError(f"{X.shape[0]} usable samples for {len(high)} coefficients")
        Phi = eval_monomials(X, high)
        A, *_ = np.linalg.lstsq(Phi, Y, rcond=None)
        coef = np.hstack([J, A.T])
        Y = Y - Phi @ A
    rms = float(scale * np.sqrt(np.mean(np.sum(Y**2, axis=1)))) if X.shape[0] else float("nan")
    return PolynomialModel(z_star=z_star, scale=float(scale), exps=tuple(lin + high), coef=coef,
                           rms=rms, n_used=int(X.shape[0]))
