"""Quadratic Lyapunov functions of the linearised stride maps (paper Section IV-C).

V_p(z) = (z - z*_p)' S_p (z - z*_p), with S_p the solution of the discrete Lyapunov equation
J_p' S_p J_p - S_p = -Q of the linearisation J_p = d rho_p/dz at the fixed point z*_p. Such a V_p
satisfies the quadratic bounds (11) with chi_1(r) = lambda_min(S_p) r^2, chi_2(r) = lambda_max(S_p) r^2.
This module also gives the geometry of the sub-level sets {V_p <= level} (ellipses in 2-D).

Units: z = (q1', theta') is in rad/s; S_p is dimensionless (Q = I), so V_p and every level of it
are in (rad/s)^2.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import DriftlessError


def lyapunov_matrix(J, Q=None) -> np.ndarray:
    """S solving the discrete Lyapunov equation J' S J - S = -Q (paper Section IV-C).

    V(z) = (z - z*)' S (z - z*) then satisfies (11), and (12) for the linearised map with any rate
    epsilon above ``linear_decrease_ratio(J, S)``.

    Args:
        J: Jacobian d rho_p/dz at the fixed point, (2, 2) (or any square matrix).
        Q: positive definite right-hand side, same shape as J; the identity if None.

    Returns:
        S, symmetric positive definite, same shape as J (symmetrised against round-off).

    Raises:
        DriftlessError: J is not Schur stable (spectral radius >= 1), so no such S exists.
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
    """Largest modulus of the eigenvalues of J.

    Args:
        J: square matrix, e.g. the stride-map Jacobian d rho_p/dz at z*_p.

    Returns:
        max |lambda_i(J)|; below 1 iff the linearised map's fixed point is exponentially stable.
    """
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(J, dtype=float)))))


def linear_decrease_ratio(J, S) -> float:
    """max over z != 0 of V(J z) / V(z) = largest eigenvalue of the pencil (J' S J, S).

    This is the smallest epsilon for which (12) holds for the linearised map: any certified
    epsilon must exceed it. With Q = I it equals 1 - 1/lambda_max(S).

    Args:
        J: Jacobian d rho_p/dz at z*_p, (2, 2).
        S: Lyapunov matrix of V_p, symmetric positive definite, (2, 2).

    Returns:
        The ratio, in [0, 1) for a Schur-stable J and S from ``lyapunov_matrix``.
    """
    J = np.asarray(J, dtype=float)
    return float(np.max(scipy.linalg.eigh(J.T @ S @ J, S, eigvals_only=True)))


def lyapunov_value(Z, z_star, S) -> np.ndarray:
    """V(z) = (z - z*)' S (z - z*) for each row of Z.

    Args:
        Z: states z = (q1', theta') in rad/s, shape (n, 2) or (2,).
        z_star: fixed point z*_p, (2,), rad/s.
        S: Lyapunov matrix, (2, 2).

    Returns:
        V at every row, shape (n,), in (rad/s)^2; NaN rows of Z give NaN.
    """
    D = np.atleast_2d(np.asarray(Z, dtype=float)) - np.asarray(z_star, dtype=float)
    return np.einsum("ni,ij,nj->n", D, np.asarray(S, dtype=float), D)


def _sqrt_inverse(S) -> np.ndarray:
    """A with A A' = S^{-1}, so z = z* + sqrt(level) A u maps the unit circle onto {V = level}."""
    L = np.linalg.cholesky(np.asarray(S, dtype=float))
    return np.linalg.inv(L).T


def ellipse_boundary(z_star, S, level: float, n: int = 200) -> np.ndarray:
    """Points on the boundary {V = level} of a sub-level set, counter-clockwise (Fig. 3).

    Args:
        z_star: centre z*_p, (2,), rad/s.
        S: Lyapunov matrix, (2, 2), positive definite.
        level: the level of V, (rad/s)^2, >= 0.
        n: number of points, equally spaced in the unit-circle parameter.

    Returns:
        Array (n, 2) of states z in rad/s.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return ellipse_point(z_star, S, level, t)


def ellipse_point(z_star, S, level: float, t) -> np.ndarray:
    """Points of {V = level} at angles t of the unit-circle parametrisation.

    Args:
        z_star: centre z*_p, (2,), rad/s.
        S: Lyapunov matrix, (2, 2), positive definite.
        level: the level of V, (rad/s)^2, >= 0.
        t: parameter angles in rad, shape (m,).

    Returns:
        Array (m, 2) of states z in rad/s with V(z) = level.
    """
    u = np.stack([np.cos(t), np.sin(t)], axis=-1)
    return np.asarray(z_star, dtype=float) + np.sqrt(level) * u @ _sqrt_inverse(S).T


def sample_sublevel(z_star, S, level: float, n: int, rng, boundary_fraction: float = 0.25) -> np.ndarray:
    """Random points in {V <= level}: uniform inside, plus a fraction exactly on the boundary.

    Args:
        z_star: centre z*_p, (2,), rad/s.
        S: Lyapunov matrix, (2, 2), positive definite.
        level: the level of V, (rad/s)^2, >= 0.
        n: number of points.
        rng: numpy Generator.
        boundary_fraction: share of the n points placed on {V = level}.

    Returns:
        Array (n, 2) of states z in rad/s; the first round(boundary_fraction n) lie on the boundary.
    """
    nb = int(round(boundary_fraction * n))
    r = np.sqrt(rng.uniform(size=n))
    r[:nb] = 1.0
    t = rng.uniform(0.0, 2.0 * np.pi, size=n)
    u = r[:, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)
    return np.asarray(z_star, dtype=float) + np.sqrt(level) * u @ _sqrt_inverse(S).T


def bounding_box(z_star, S, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact axis-aligned box of {V <= level}: z*_k -/+ sqrt(level (S^{-1})_kk).

    Args:
        z_star: centre z*_p, (2,), rad/s.
        S: Lyapunov matrix, (2, 2), positive definite.
        level: the level of V, (rad/s)^2, >= 0.

    Returns:
        (lo, hi), two arrays (2,) in rad/s.
    """
    half = np.sqrt(level * np.diag(np.linalg.inv(np.asarray(S, dtype=float))))
    z = np.asarray(z_star, dtype=float)
    return z - half, z + half
