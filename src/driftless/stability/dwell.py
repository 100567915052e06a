"""The dwell-time bound of Theorem 1: mu(kappa) and N_d from (13).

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
    """max over D minus N(kappa) of V_pi/V_pj, i != j (at least 1; 1 if the set is empty or P = 1)."""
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
    """Right-hand side of (13): log(mu omega_max / omega_min) / log(1 / epsilon)."""
    omegas = np.asarray(omegas, dtype=float)
    return float(math.log(mu_value * np.max(omegas) / np.min(omegas)) / math.log(1.0 / epsilon))


def dwell_time(bound: float) -> int:
    """Smallest integer N_d >= bound with N_d >= 1 (a dwell time counts strides)."""
    return max(1, int(math.ceil(bound)))
