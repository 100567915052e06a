"""The dwell-time bound of Theorem 1 for the switched system (10): mu(kappa) and N_d from (13).

mu(kappa) bounds V_pi / V_pj over D minus N(kappa) for all pairs of primitives; D is the
intersection of the certified sub-level sets {V_p <= c_p}, where every V_p satisfies (11)-(12).
It is computed NUMERICALLY, not certified: dense uniform samples of the bounding box of D, plus
dense points on the boundaries of every N_q(kappa) and every {V_p = c_p}, kept if they lie in the
closure of D minus N(kappa); the best candidates of each pair are refined by SLSQP under the
constraints kappa <= V_p <= c_p. The supremum of a ratio of two positive quadratics over this
compact 2-D set is attained and the refinement makes the estimate accurate to solver tolerance,
but it is an estimate from below of the true supremum. ``mu_bound`` gives a certified upper bound
of the same quantity by the S-procedure (one small SDP per pair, its certificate re-checked).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from .lyapunov import bounding_box, ellipse_boundary
from .sets import sublevel_values
import cvxpy as cp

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


_MU_REL_MARGIN = 1e-6    # m_safe = m (1 + 1e-6) + 1e-9 over the solver's optimum
_MU_ABS_MARGIN = 1e-9
_PSD_MARGIN = 1e-12      # verified min eigenvalue >= 1e-12 x (sum of the norms of the terms)
_N_REPAIR = 200


def mu_bound(kappa: float, z_stars, Ss, levels) -> float:
    """A certified upper bound of mu(kappa) of Theorem 1, by the S-procedure (one SDP per pair).

    Same quantity as ``mu``: the max over ordered pairs (i, j), i != j, of the sup of V_i / V_j
    over D minus N(kappa), where D = intersection_p {V_p <= c_p} and N(kappa) = union_q
    {V_q <= kappa}: the WHOLE union is removed, i.e. the set is
    {z : V_p(z) <= c_p and V_p(z) >= kappa for every p} (its closure; the sup is the same). As
    ``mu`` does, the result is at least 1 (Theorem 1 takes mu(kappa) > 1 in (13)); with P < 2 it
    is 1.

    For each pair, with x = [z; 1] and every quadratic written x' Q x, it minimises m subject to

        m A_j - A_i - sum_p lambda_p C_p - sum_q sigma_q K_q  >> 0,   m >= 1, lambda, sigma >= 0,

    where A_p is V_p, C_p is c_p - V_p and K_q is V_q - kappa: the matrix being positive
    semidefinite means m V_j - V_i >= sum lambda_p (c_p - V_p) + sum sigma_q (V_q - kappa) for
    every z, hence >= 0 on the set, so V_i / V_j <= m there (V_j >= kappa > 0). It is solved with
    cvxpy / Clarabel in coordinates shifted to the centroid of the z*_p and scaled by powers of two
    (the ratios are invariant). The solver's answer is then not trusted: its multipliers are
    clipped to >= 0, m is replaced by m_safe = m (1 + 1e-6) + 1e-9, and the 3x3 matrix is checked
    with numpy.linalg.eigvalsh to have min eigenvalue >= 1e-12 x (sum of the norms of its terms),
    a margin far above the rounding of summing it and of the eigenvalue solver. If the check
    fails, m_safe is increased by the least step (found by doubling and bisection) that makes it
    pass, alone or together with sigma_j (by the same step, or by half of it, which adds a
    multiple of the positive definite A_j + kappa E_33 and so always succeeds); the check is also
    tried with the solver's negligible multipliers (< 1e-6 of the largest) set to 0. Only values
    that passed the check are returned, so the bound holds for the quadratics as represented by
    the floating-point 3x3 matrices; the rounding of forming them from z*_p, S_p (relative
    ~1e-16 per entry) is not tracked and is far below the 1e-6 margin.

    The S-procedure with several constraints is sufficient, not necessary, so the bound may exceed
    the true mu(kappa) (see tests/stability/test_mu_bound.py for the measured gap).

    Args:
        kappa: level of N(kappa) = union_p {V_p <= kappa}, (rad/s)^2, > 0.
        z_stars: fixed points z*_p, P arrays (2,), rad/s.
        Ss: Lyapunov matrices S_p, P arrays (2, 2), symmetric positive definite.
        levels: certified levels c_p, (P,), (rad/s)^2; D is the intersection of {V_p <= c_p}.

    Returns:
        An upper bound of mu(kappa) (dimensionless, >= 1) to use in the dwell-time bound (13);
        math.inf if for some pair the S-procedure gives no bound (the SDP is infeasible, or the
        solver fails, or its certificate cannot be repaired) -- then (13) gives no finite N_d.
    """
    P = len(z_stars)
    if P < 2:
        return 1.0
    kappa = float(kappa)
    zs = np.array([np.asarray(z, dtype=float).reshape(2) for z in z_stars])
    Sm = np.array([0.5 * (np.asarray(S, dtype=float) + np.asarray(S, dtype=float).T) for S in Ss])
    c = np.asarray(levels, dtype=float).reshape(P)
    # shifted, scaled coordinates y = (z - z_bar) / s and values W = V / v (s, v powers of two)
    z_bar = np.mean(zs, axis=0)
    half = np.array([np.sqrt(np.abs(ci) * np.diag(np.linalg.inv(S))) for S, ci in zip(Sm, c)])
    length = max(float(np.max(half)), float(np.max(np.abs(zs - z_bar))), 1e-300)
    s = 2.0 ** round(math.log2(length))
    v = 2.0 ** round(math.log2(max(float(np.max(np.abs(c))), kappa, 1e-300)))
    ys = (zs - z_bar) / s
    Sy = Sm * (s * s / v)
    A = np.array([_homogeneous(S, y) for S, y in zip(Sy, ys)])
    E = np.zeros((3, 3))
    E[2, 2] = 1.0
    C = np.array([(ci / v) * E - Ap for ci, Ap in zip(c, A)])
    K = np.array([Ap - (kappa / v) * E for Ap in A])
    best = 1.0
    for i in range(P):
        for j in range(P):
            if i != j:
                best = max(best, _pair_bound(i, j, A, C, K))
                if math.isinf(best):
                    return math.inf
    return best


def _homogeneous(S, y) -> np.ndarray:
    """3x3 Q with (z - y)' S (z - y) = [z; 1]' Q [z; 1]."""
    Sy = S @ y
    return np.block([[S, -Sy[:, None]], [-Sy[None, :], np.array([[float(y @ Sy)]])]])


def _pair_bound(i, j, A, C, K) -> float:
    """Verified least m (>= 1) with V_i <= m V_j on the set, for one ordered pair; inf if none."""

    P = A.shape[0]
    m = cp.Variable()
    lam = cp.Variable(P, nonneg=True)
    sig = cp.Variable(P, nonneg=True)
    X = cp.Variable((3, 3), PSD=True)
    expr = (m * A[j] - A[i] - sum(lam[p] * C[p] for p in range(P))
            - sum(sig[q] * K[q] for q in range(P)))
    prob = cp.Problem(cp.Minimize(m), [X == expr, m >= 1.0])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return math.inf
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or m.value is None:
        return math.inf
    lam_v = np.maximum(np.asarray(lam.value, dtype=float), 0.0)
    sig_v = np.maximum(np.asarray(sig.value, dtype=float), 0.0)
    m_safe = max(1.0, float(m.value)) * (1.0 + _MU_REL_MARGIN) + _MU_ABS_MARGIN
    if not np.all(np.isfinite(lam_v)) or not np.all(np.isfinite(sig_v)) or not math.isfinite(m_safe):
        return math.inf
    # candidate multipliers: the solver's (clipped to >= 0), and the same with the interior-point
    # noise (entries below 1e-6 of the largest) set to 0; any lambda, sigma >= 0 give a valid
    # certificate, so the check below alone decides
    scale = max(1.0, float(np.max(lam_v)), float(np.max(sig_v)))
    cands = [(lam_v, sig_v), (np.where(lam_v < 1e-6 * scale, 0.0, lam_v),
                              np.where(sig_v < 1e-6 * scale, 0.0, sig_v))]
    best = math.inf
    for lam_c, sig_c in cands:
        if _certified(m_safe, lam_c, sig_c, i, j, A, C, K):
            return m_safe
        # repair: the least step t (doubling, then bisection) along one of three directions, each
        # keeping lambda, sigma >= 0: m + t (adds t A_j, PSD); m + t with sigma_j + t (adds
        # t kappa E33, fixing the null direction [z*_j; 1] of A_j); m + t with sigma_j + t/2 (adds
        # (t/2)(A_j + kappa E33), positive definite, so it always succeeds for t large enough; it
        # goes first, and the other two only search below the step it found).
        for share in (0.5, 1.0, 0.0):
            cap = best - m_safe
            t = _least_step(m_safe, lam_c, sig_c, share, i, j, A, C, K, cap)
            best = min(best, m_safe + t)
    return best


def _least_step(m, lam, sig, share, i, j, A, C, K, cap=math.inf) -> float:
    """Least t (to ~1e-3 relative) making the certificate at m + t, sigma_j + share t pass; inf if
    there is none up to cap (or in 200 doublings)."""
    def ok(t):
        s = sig.copy()
        s[j] += share * t
        return _certified(m + t, lam, s, i, j, A, C, K)

    # the step adds t D, D = A_j - share K_j, which raises the min eigenvalue by at most
    # t lambda_max(D): start from that lower bound of the step needed
    deficit = _margin(m, lam, sig, i, j, A, C, K)
    top = float(np.linalg.eigvalsh(A[j] - share * K[j])[-1])
    first = max(deficit / top if top > 0.0 else 0.0, 1e-15 * m)
    hi = first
    for _ in range(_N_REPAIR):
        if hi > cap:
            return math.inf
        if ok(hi):
            break
        hi *= 2.0
    else:
        return math.inf
    lo = 0.5 * hi
    if hi <= first:
        return hi
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _terms(m, lam, sig, i, j, A, C, K):
    """The terms of the certificate matrix m A_j - A_i - sum lambda_p C_p - sum sigma_q K_q."""
    return [m * A[j], -A[i]] + [-lam[p] * C[p] for p in range(len(lam))] \
        + [-sig[q] * K[q] for q in range(len(sig))]


def _margin(m, lam, sig, i, j, A, C, K) -> float:
    """How far the certificate matrix is below the required min eigenvalue (<= 0: it passes)."""
    terms = _terms(m, lam, sig, i, j, A, C, K)
    M = np.sum(terms, axis=0)
    M = 0.5 * (M + M.T)
    tol = _PSD_MARGIN * sum(float(np.linalg.norm(t)) for t in terms)
    return tol - float(np.linalg.eigvalsh(M)[0])


def _certified(m, lam, sig, i, j, A, C, K) -> bool:
    """Whether the certificate matrix passes the eigenvalue check (min eig >= its margin)."""
    return _margin(m, lam, sig, i, j, A, C, K) <= 0.0
