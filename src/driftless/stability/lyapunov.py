"""Quadratic Lyapunov functions of the linearised stride maps (paper Section IV-C).

V_p(z) = (z - z*_p)' S_p (z - z*_p), with S_p the solution of the discrete Lyapunov equation
J_p' S_p J_p - S_p = -Q of the linearisation J_p = d rho_p/dz at the fixed point z*_p. Such a V_p
satisfies the quadratic bounds (11) with chi_1(r) = lambda_min(S_p) r^2, chi_2(r) = lambda_max(S_p) r^2.
This module also gives the geometry of the sub-level sets {V_p <= level} (ellipses in 2-D).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import DriftlessError


def lyapunov_matrix(J, Q=None) -> np.ndarray:
    """S solving J' S J - S = -Q (Q = I by default); S is symmetric positive definite.

    Raises DriftlessError when J is not Schur stable (spectral radius >= 1): then no such S exists.
    """
    J = np.asarray(J, dtype=float)
    Q = np.eye(J.shape[0]) if Q is None else np.asarray(Q, dtype=float)
    radius = spectral_radius(J)
    if not radius < 1.0:
        raise DriftlessError(f"stride-map Jacobian has spectral radius {radius:.4g} >= 1: the fixed "
                             "point is not exponentially stable, no quadratic Lyapunov function exists")
    # scipy solves A X A^H - X + Q = 0; with A = J' this is J' X J - X = -Q.
    S = scipy.linalg.solve_discrete_lyapunov(J.T, Q)
    return 0.5 * (S + S.T)


def spectral_radius(J) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(J, dtype=float)))))


def linear_decrease_ratio(J, S) -> float:
    """max over z != 0 of V(J z) / V(z) = largest eigenvalue of the pencil (J' S J, S).

    This is the smallest epsilon for which (12) holds for the linearised map: any certified
    epsilon must exceed it. With Q = I it equals 1 - 1/lambda_max(S).
    """
    J = np.asarray(J, dtype=float)
    return float(np.max(scipy.linalg.eigh(J.T @ S @ J, S, eigvals_only=True)))


def lyapunov_value(Z, z_star, S) -> np.ndarray:
    """V(z) = (z - z*)' S (z - z*) for each row of Z (shape (n, 2) -> (n,)); NaN rows give NaN."""
    D = np.atleast_2d(np.asarray(Z, dtype=float)) - np.asarray(z_star, dtype=float)
    return np.einsum("ni,ij,nj->n", D, np.asarray(S, dtype=float), D)


def _sqrt_inverse(S) -> np.ndarray:
    """A with A A' = S^{-1}, so z = z* + sqrt(level) A u maps the unit circle onto {V = level}."""
    L = np.linalg.cholesky(np.asarray(S, dtype=float))
    return np.linalg.inv(L).T


def ellipse_boundary(z_star, S, level: float, n: int = 200) -> np.ndarray:
    """n points (n, 2) on the boundary {V = level} of the sub-level set, counter-clockwise (Fig. 3)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return ellipse_point(z_star, S, level, t)


def ellipse_point(z_star, S, level: float, t) -> np.ndarray:
    """Points of {V = level} at angles t of the unit-circle parametrisation (shape (len(t), 2))."""
    u = np.stack([np.cos(t), np.sin(t)], axis=-1)
    return np.asarray(z_star, dtype=float) + np.sqrt(level) * u @ _sqrt_inverse(S).T


def sample_sublevel(z_star, S, level: float, n: int, rng, boundary_fraction: float = 0.25) -> np.ndarray:
    """n points in {V <= level}: uniform in the interior, plus a fraction exactly on the boundary."""
    nb = int(round(boundary_fraction * n))
    r = np.sqrt(rng.uniform(size=n))
    r[:nb] = 1.0
    t = rng.uniform(0.0, 2.0 * np.pi, size=n)
    u = r[:, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)
    return np.asarray(z_star, dtype=float) + np.sqrt(level) * u @ _sqrt_inverse(S).T


def bounding_box(z_star, S, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact axis-aligned box (lo, hi) of {V <= level}: z*_k -/+ sqrt(level (S^{-1})_kk)."""
    half = np.sqrt(level * np.diag(np.linalg.inv(np.asarray(S, dtype=float))))
    z = np.asarray(z_star, dtype=float)
    return z - half, z + half
