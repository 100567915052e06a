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
    """Exponents (i, j) with min_degree <= i + j <= max_degree, by degree then by decreasing i."""
    return [(d - j, j) for d in range(min_degree, max_degree + 1) for j in range(d + 1)]


def eval_monomials(X, exps: list[Exponent]) -> np.ndarray:
    """Matrix (n, len(exps)) of the monomials x1^i x2^j at the rows of X (n, 2)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    return np.stack([X[:, 0] ** i * X[:, 1] ** j for i, j in exps], axis=-1)


def poly_add(*polys: dict) -> dict:
    out: dict = {}
    for p in polys:
        for e, c in p.items():
            out[e] = out[e] + c if e in out else c
    return out


def poly_scale(p: dict, s) -> dict:
    return {e: s * c for e, c in p.items()}


def poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for (i1, j1), a in p.items():
        for (i2, j2), b in q.items():
            e = (i1 + i2, j1 + j2)
            out[e] = out[e] + a * b if e in out else a * b
    return out


def quadratic_form(S, f: list[dict]) -> dict:
    """The polynomial f(x)' S f(x) for a vector f = [f_1, f_2] of polynomials."""
    return poly_add(*(poly_scale(poly_mul(f[i], f[k]), float(S[i][k]))
                      for i in range(2) for k in range(2)))


@dataclass(frozen=True, eq=False)
class PolynomialModel:
    """Polynomial model rho~(z) of a stride map in scaled coordinates x = (z - z_star) / scale.

    ``coef`` (2, m) multiplies the monomials ``exps`` (degrees 1..degree, the linear ones equal to
    the Jacobian); ``rms`` is the root-mean-square error of the model on its fit samples, in the
    units of z; ``n_used`` counts the samples where the true map was defined (non-NaN).
    """

    z_star: np.ndarray
    scale: float
    exps: tuple[Exponent, ...]
    coef: np.ndarray
    rms: float
    n_used: int

    def components(self) -> list[dict]:
        """f(x) = (rho~(z* + scale x) - z*) / scale as two polynomial dicts in x."""
        return [{e: float(c) for e, c in zip(self.exps, row)} for row in self.coef]

    def __call__(self, Z) -> np.ndarray:
        X = (np.atleast_2d(np.asarray(Z, dtype=float)) - self.z_star) / self.scale
        return self.z_star + self.scale * eval_monomials(X, list(self.exps)) @ self.coef.T


def sample_disk(center, radius: float, n: int, rng) -> np.ndarray:
    """n points uniformly distributed in the Euclidean disk of the given centre and radius."""
    r = radius * np.sqrt(rng.uniform(size=n))
    t = rng.uniform(0.0, 2.0 * np.pi, size=n)
    return np.asarray(center, dtype=float) + r[:, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)


def fit_polynomial_model(Z, rho_Z, z_star, J, scale: float, degree: int) -> PolynomialModel:
    """Least-squares polynomial model of rho from samples Z -> rho_Z (rows with NaN are dropped).

    Constant term 0 and linear term J are imposed (fixed point and Jacobian known exactly); the
    coefficients of degrees 2..degree minimise the squared error at the samples.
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
