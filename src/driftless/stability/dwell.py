"""The dwell-time bound of Theorem 1 for the switched system (10): mu(kappa) and N_d from (13).

mu(kappa) bounds V_pi / V_pj over D minus N(kappa) for all pairs of primitives; D is the
intersection of the certified sub-level sets {V_p <= c_p}, where every V_p satisfies (11)-(12).
It is computed NUMERICALLY, not certified: dense uniform samples of the bounding box of D, plus
dense points on the boundaries of every N_q(kappa) and every {V_p = c_p}, kept if they lie in the
closure of D minus N(kappa); the best candidates of each pair are refined by SLSQP under the
constraints kappa <= V_p <= c_p. The supremum of a ratio of two positive quadratics over this
compact 2-D set is attained and the refinement makes the estimate accurate to solver tolerance,
but it is an estimate from below of the true supremum.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from .lyapunov import bounding_box, ellipse_boundary
from .sets import sublevel_values

_TOL = 1e-12
_N_REFINE = 3


def mu(kappa: float, z_stars, Ss, levels_D, n_samples: int, rng) -> float:
    """mu(kappa) of Theorem 1: the max over D minus N(kappa) of V_pi/V_pj, i != j.

    A numerical estimate (see the module docstring), used in the dwell-time bound (13).

    Args:
        kappa: level of N(kappa) = union_p {V_p <= kappa}, (rad/s)^2.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2).
        levels_D: certified levels c_p, (P,), (rad/s)^2; D is the intersection of {V_p <= c_p}.
        n_samples: uniform samples of the bounding box of D.
        rng: numpy Generator for those samples.

    Returns:
        The estimate, at least 1 (exactly 1 if P = 1 or the set D minus N(kappa) is empty).
    """
    P = len(z_stars)
    levels_D = np.asarray(levels_D, dtype=float)
    if P < 2:
        return 1.0
    boxes = [bounding_box(z, S, c) for z, S, c in zip(z_stars, Ss, levels_D)]
    lo = np.max([b[0] for b in boxes], axis=0)
    hi = np.min([b[1] for b in boxes], axis=0)
    if np.any(lo > hi):
        return 1.0
    cand = [lo + (hi - lo) * rng.uniform(size=(n_samples, 2))]
    for z, S, c in zip(z_stars, Ss, levels_D):
        cand += [ellipse_boundary(z, S, kappa, 720), ellipse_boundary(z, S, c, 720)]
    Z = np.vstack(cand)
    V = sublevel_values(Z, z_stars, Ss)
    keep = np.all((V <= levels_D[:, None] * (1 + _TOL)) & (V >= kappa * (1 - _TOL)), axis=0)
    Z, V = Z[keep], V[:, keep]
    if Z.shape[0] == 0:
        return 1.0
    scale = float(np.max(hi - lo))
    best = 1.0
    for i in range(P):
        for j in range(P):
            if i == j:
                continue
            r = V[i] / V[j]
            best = max(best, float(np.max(r)))
            for k in np.argsort(r)[-_N_REFINE:]:
                best = max(best, _refine(i, j, Z[k], kappa, z_stars, Ss, levels_D, scale))
    return best


def _refine(i, j, z0, kappa, z_stars, Ss, levels_D, scale) -> float:
    """Local max of V_i/V_j from z0 under kappa <= V_p <= c_p; -inf if it ends infeasible."""
    def values(y):
        return sublevel_values(z0 + scale * y[None, :], z_stars, Ss)[:, 0]

    cons = [{"type": "ineq", "fun": lambda y: 1.0 - values(y) / levels_D},
            {"type": "ineq", "fun": lambda y: values(y) / kappa - 1.0}]
    res = minimize(lambda y: -values(y)[i] / values(y)[j], np.zeros(2), method="SLSQP",
                   constraints=cons, options={"ftol": 1e-14, "maxiter": 200})
    v = values(res.x)
    if np.all(v <= levels_D * (1 + 1e-9)) and np.all(v >= kappa * (1 - 1e-9)):
        return float(v[i] / v[j])
    return -math.inf


def dwell_bound(mu_value: float, omegas, epsilon: float) -> float:
    """Right-hand side of (13): log(mu omega_max / omega_min) / log(1 / epsilon).

    Args:
        mu_value: mu(kappa) of Theorem 1 (>= 1).
        omegas: omega_p(kappa) for every primitive, (P,), (rad/s)^2.
        epsilon: decrease rate of (12), in (0, 1).

    Returns:
        The lower bound on the dwell time, in strides (a real number; see ``dwell_time``).
    """
    omegas = np.asarray(omegas, dtype=float)
    return float(math.log(mu_value * np.max(omegas) / np.min(omegas)) / math.log(1.0 / epsilon))


def dwell_time(bound: float) -> int:
    """The dwell time N_d of (13) from its bound.

    Args:
        bound: right-hand side of (13), strides (``dwell_bound``).

    Returns:
        The smallest integer N_d >= bound with N_d >= 1 (a dwell time counts strides).
    """
    return max(1, int(math.ceil(bound)))
