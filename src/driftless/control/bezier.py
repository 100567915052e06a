"""Bezier polynomials for the virtual constraints h_d(theta) (paper Section II).

See docs/architecture.md §3.

h_d(s) = sum_k alpha_k C(M, k) s^k (1 - s)^(M - k), s = (theta - theta+)/(theta- - theta+).
Written with generic array arithmetic so the same code serves numpy and CasADi symbols.
"""

from __future__ import annotations

from math import comb

import numpy as np


def bernstein(M: int, s, deriv: int = 0):
    """The M+1 Bernstein basis polynomials of degree M (or their s-derivatives) at s."""
    if deriv == 0:
        return [comb(M, k) * s**k * (1 - s) ** (M - k) for k in range(M + 1)]
    lower = bernstein(M - 1, s, deriv - 1) if M >= 1 else []
    # d/ds B_{k,M} = M (B_{k-1,M-1} - B_{k,M-1})
    out = []
    for k in range(M + 1):
        a = lower[k - 1] if 1 <= k <= M else 0.0
        b = lower[k] if k <= M - 1 else 0.0
        out.append(M * (a - b))
    return out


def bezier(alpha, s, deriv: int = 0):
    """Rows of ``alpha`` (n x (M+1)) as Bezier polynomials in s; d^deriv/ds^deriv, shape (n,)."""
    M = alpha.shape[1] - 1
    basis = bernstein(M, s, deriv)
    return sum(alpha[:, k] * basis[k] for k in range(M + 1))


def bezier_np(alpha: np.ndarray, s: float, deriv: int = 0) -> np.ndarray:
    return np.asarray(bezier(np.asarray(alpha, float), float(s), deriv), float)


def elevate(alpha: np.ndarray) -> np.ndarray:
    """The same polynomials as Bezier coefficients of one degree more (degree elevation).

    Args:
        alpha: (n, M+1) coefficients.
    Returns:
        (n, M+2) coefficients.
    """
    a = np.asarray(alpha, float)
    M = a.shape[1] - 1
    out = np.zeros((a.shape[0], M + 2))
    for k in range(M + 2):
        lo = a[:, k - 1] if k >= 1 else 0.0
        hi = a[:, k] if k <= M else 0.0
        out[:, k] = k / (M + 1) * lo + (1 - k / (M + 1)) * hi
    return out


def subdivide(alpha: np.ndarray, s: float) -> np.ndarray:
    """The coefficients of the same curve on [s, 1], reparametrised to [0, 1] (de Casteljau).

    Args:
        alpha: (n, M+1) coefficients; s: where the piece starts, in [0, 1).
    Returns:
        (n, M+1) coefficients b with bezier(b, u) = bezier(alpha, s + u (1 - s)).
    """
    level = np.asarray(alpha, float)
    M = level.shape[1] - 1
    tails = [level[:, -1]]
    for _ in range(M):
        level = (1 - s) * level[:, :-1] + s * level[:, 1:]
        tails.append(level[:, -1])
    return np.column_stack(tails[::-1])
