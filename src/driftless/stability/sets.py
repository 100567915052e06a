"""The sets of Theorem 1 and (19): N_p, N, M_p, M-bar, M-underbar, D and the box B_R.

Every set is a sub-level set {V_p <= level} of a quadratic (an ellipse), or a union or intersection
of such. Maxima of a quadratic V_p over an ellipse {V_q <= level} are attained on its boundary
(V_p is convex); they are computed on a dense parametrisation of the boundary (720 angles) refined
by a bounded scalar optimisation around the best angle, which is exact to ~1e-12 in 2-D.
Membership tests treat the sets as closed, with a relative slack of 1e-12 for round-off (a point
computed on a boundary counts as inside).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from .lyapunov import ellipse_point, lyapunov_value

_N_ANGLES = 720
_SLACK = 1.0 + 1e-12


def max_on_ellipse(z_obj, S_obj, z_e, S_e, level: float) -> float:
    """max of (z - z_obj)' S_obj (z - z_obj) over the ellipse {(z - z_e)' S_e (z - z_e) <= level}."""
    if level <= 0.0:
        return float(lyapunov_value(z_e, z_obj, S_obj)[0])

    def value(t):
        return lyapunov_value(ellipse_point(z_e, S_e, level, np.atleast_1d(t)), z_obj, S_obj)

    t = np.linspace(0.0, 2.0 * np.pi, _N_ANGLES, endpoint=False)
    k = int(np.argmax(value(t)))
    h = 2.0 * np.pi / _N_ANGLES
    res = minimize_scalar(lambda s: -value(s)[0], bounds=(t[k] - h, t[k] + h), method="bounded",
                          options={"xatol": 1e-13})
    return float(max(-res.fun, value(t[k])[0]))


def omega(kappa: float, z_stars, Ss) -> np.ndarray:
    """omega_p(kappa) = max over N(kappa) = union_q {V_q <= kappa} of V_p, for every p (Theorem 1)."""
    P = len(z_stars)
    return np.array([max(max_on_ellipse(z_stars[p], Ss[p], z_stars[q], Ss[q], kappa)
                         for q in range(P)) for p in range(P)])


def union_contained(z_stars, Ss, levels_in, levels_out) -> bool:
    """True iff the union of {V_q <= levels_in[q]} lies in the intersection of {V_p <= levels_out[p]}.

    Used for M-bar(kappa) subset D (levels_in = omega, levels_out = certified levels c_p).
    """
    P = len(z_stars)
    return all(max_on_ellipse(z_stars[p], Ss[p], z_stars[q], Ss[q], levels_in[q])
               <= levels_out[p] * _SLACK for p in range(P) for q in range(P))


def required_radius(z_stars, Ss, levels, z_bar) -> float:
    """Smallest R with union_q {V_q <= levels[q]} inside {||z - z_bar||_inf <= R}, (19).

    Exact: the support function of an ellipse gives max |z_k - z_bar_k| over {V_q <= l} as
    |z*_q,k - z_bar_k| + sqrt(l (S_q^{-1})_kk).
    """
    z_bar = np.asarray(z_bar, dtype=float)
    return float(max(np.max(np.abs(np.asarray(z, dtype=float) - z_bar)
                            + np.sqrt(level * np.diag(np.linalg.inv(S))))
                     for z, S, level in zip(z_stars, Ss, levels)))


def sublevel_values(Z, z_stars, Ss) -> np.ndarray:
    """V_p at the rows of Z for every p: shape (P, n)."""
    return np.stack([lyapunov_value(Z, z, S) for z, S in zip(z_stars, Ss)])


def in_union(Z, z_stars, Ss, levels) -> np.ndarray:
    """Membership (n,) in union_p {V_p <= levels[p]} (N(kappa), M-bar(kappa))."""
    levels = np.asarray(levels, dtype=float)[:, None] * _SLACK
    return np.any(sublevel_values(Z, z_stars, Ss) <= levels, axis=0)


def in_intersection(Z, z_stars, Ss, levels) -> np.ndarray:
    """Membership (n,) in the intersection of {V_p <= levels[p]} (M-underbar(kappa), D)."""
    levels = np.asarray(levels, dtype=float)[:, None] * _SLACK
    return np.all(sublevel_values(Z, z_stars, Ss) <= levels, axis=0)


def in_box(Z, z_bar, R: float) -> np.ndarray:
    """Membership (n,) in B_R(z_bar) = {||z - z_bar||_inf <= R}, (19)."""
    Z = np.atleast_2d(np.asarray(Z, dtype=float))
    return np.max(np.abs(Z - np.asarray(z_bar, dtype=float)), axis=1) <= R * _SLACK
