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
    """max of (z - z_obj)' S_obj (z - z_obj) over the ellipse {(z - z_e)' S_e (z - z_e) <= level}.

    Args:
        z_obj: centre of the objective quadratic, (2,), rad/s.
        S_obj: matrix of the objective quadratic, (2, 2), positive definite.
        z_e: centre of the ellipse, (2,), rad/s.
        S_e: matrix of the ellipse, (2, 2), positive definite.
        level: level of the ellipse, (rad/s)^2; <= 0 means the single point z_e.

    Returns:
        The maximum, (rad/s)^2 (attained on the boundary; 720 angles refined by a bounded search).
    """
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
    """omega_p(kappa) = max over N(kappa) = union_q {V_q <= kappa} of V_p, for every p (Theorem 1).

    Args:
        kappa: level of N(kappa), (rad/s)^2.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).

    Returns:
        omega_p(kappa) for p = 0..P-1, shape (P,), (rad/s)^2; M_p(kappa) = {V_p <= omega_p}.
    """
    P = len(z_stars)
    return np.array([max(max_on_ellipse(z_stars[p], Ss[p], z_stars[q], Ss[q], kappa)
                         for q in range(P)) for p in range(P)])


def union_contained(z_stars, Ss, levels_in, levels_out) -> bool:
    """True iff the union of {V_q <= levels_in[q]} lies in the intersection of {V_p <= levels_out[p]}.

    Used for M-bar(kappa) subset D (levels_in = omega, levels_out = certified levels c_p).

    Args:
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).
        levels_in: levels of the sets of the union, (P,), (rad/s)^2.
        levels_out: levels of the sets of the intersection, (P,), (rad/s)^2.

    Returns:
        Whether the inclusion holds (with a relative slack of 1e-12).
    """
    P = len(z_stars)
    return all(max_on_ellipse(z_stars[p], Ss[p], z_stars[q], Ss[q], levels_in[q])
               <= levels_out[p] * _SLACK for p in range(P) for q in range(P))


def required_radius(z_stars, Ss, levels, z_bar) -> float:
    """Smallest R with union_q {V_q <= levels[q]} inside {||z - z_bar||_inf <= R}, (19).

    Exact: the support function of an ellipse gives max |z_k - z_bar_k| over {V_q <= l} as
    |z*_q,k - z_bar_k| + sqrt(l (S_q^{-1})_kk).

    Args:
        z_stars: fixed points z*_q, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_q, P arrays (2, 2).
        levels: levels of the sets of the union, (P,), (rad/s)^2 (omega_q(kappa) for M-bar).
        z_bar: centre of the box, (2,), rad/s (the centroid of the fixed points).

    Returns:
        R, rad/s: B_R(z_bar) of (19) contains the union iff its half-width is at least R.
    """
    z_bar = np.asarray(z_bar, dtype=float)
    return float(max(np.max(np.abs(np.asarray(z, dtype=float) - z_bar)
                            + np.sqrt(level * np.diag(np.linalg.inv(S))))
                     for z, S, level in zip(z_stars, Ss, levels)))


def sublevel_values(Z, z_stars, Ss) -> np.ndarray:
    """V_p at the rows of Z for every primitive p.

    Args:
        Z: states, (n, 2), rad/s.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).

    Returns:
        Array (P, n) of V_p(Z[i]), (rad/s)^2.
    """
    return np.stack([lyapunov_value(Z, z, S) for z, S in zip(z_stars, Ss)])


def in_union(Z, z_stars, Ss, levels) -> np.ndarray:
    """Membership in union_p {V_p <= levels[p]} (N(kappa), M-bar(kappa)).

    Args:
        Z: states, (n, 2), rad/s.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).
        levels: one level per primitive, (P,), (rad/s)^2.

    Returns:
        Bool array (n,); boundary points count as inside.
    """
    levels = np.asarray(levels, dtype=float)[:, None] * _SLACK
    return np.any(sublevel_values(Z, z_stars, Ss) <= levels, axis=0)


def in_intersection(Z, z_stars, Ss, levels) -> np.ndarray:
    """Membership in the intersection of {V_p <= levels[p]} (M-underbar(kappa), D).

    Args:
        Z: states, (n, 2), rad/s.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).
        levels: one level per primitive, (P,), (rad/s)^2.

    Returns:
        Bool array (n,); boundary points count as inside.
    """
    levels = np.asarray(levels, dtype=float)[:, None] * _SLACK
    return np.all(sublevel_values(Z, z_stars, Ss) <= levels, axis=0)


def in_box(Z, z_bar, R: float) -> np.ndarray:
    """Membership in B_R(z_bar) = {||z - z_bar||_inf <= R}, (19).

    Args:
        Z: states, (n, 2) or (2,), rad/s.
        z_bar: centre of the box, (2,), rad/s.
        R: half-width of the box, rad/s.

    Returns:
        Bool array (n,); boundary points count as inside.
    """
    Z = np.atleast_2d(np.asarray(Z, dtype=float))
    return np.max(np.abs(Z - np.asarray(z_bar, dtype=float)), axis=1) <= R * _SLACK
