"""Region where V_p is a valid Lyapunov function with rate epsilon, (11)-(12) (paper Section IV-C).

Two steps per primitive:

1. SOS estimate on the polynomial model rho~_p (fitted on samples of the true map in a disk of
   radius r around z*_p): the largest level c, found by bisection, for which
   ``epsilon W(x) - W(f(x)) - lambda(x) (c/r^2 - W(x))`` is SOS with ``lambda`` SOS (S-procedure),
   in scaled coordinates x = (z - z*)/r where W(x) = x' S x = V(z)/r^2 and f is the model. Then
   V(rho~(z)) <= epsilon V(z) on {V <= c}. The search is capped at the largest sub-level set inside
   the fit disk (the model means nothing outside it), shrunk to exclude samples where the true map
   failed (NaN). The Gram bases have degrees 1..d (the condition) and 1..d-1 (the multiplier),
   d the model degree: both polynomials vanish to second order at x = 0.
2. Re-check on the TRUE map: dense samples of {V <= c} (interior and boundary); if any sample
   violates (12) or leaves the domain (NaN), c shrinks below the smallest V of the violators and
   fresh samples are drawn, until a round finds no violation. A certificate that sampling
   contradicts is never reported; the sampled max of V(rho(z))/V(z) is recorded.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .lyapunov import lyapunov_value, sample_sublevel
from .polynomial import (PolynomialModel, fit_polynomial_model, monomial_exponents, poly_add,
                         poly_mul, poly_scale, quadratic_form, sample_disk)
from .sos import is_feasible, sos_constraints, sos_polynomial


@dataclass(frozen=True)
class RegionEstimate:
    """Levels of {V_p <= c} from ``estimate_region`` (all levels in (rad/s)^2).

    Args:
        cap: the level the SOS search started from (largest sub-level set in the fit disk).
        c_sos: the level certified by SOS on the polynomial model.
        c: the level after the sampling re-check of the true map (c <= c_sos <= cap; 0 = nothing
            certified); (12) holds on {V_p <= c}.
        max_ratio: the sampled max of V(rho(z))/V(z) on {V <= c} (NaN if c = 0).
        fit_rms: RMS error of the polynomial model on its fit samples, rad/s.
    """

    cap: float
    c_sos: float
    c: float
    max_ratio: float
    fit_rms: float


def sos_level(model: PolynomialModel, S, epsilon: float, cap: float, iters: int) -> float:
    """Largest level c <= cap (bisection in log scale) at which the SOS decrease program holds.

    Descends geometrically (factor 4, at most ``iters`` times) from ``cap`` to a feasible level,
    then bisects ``iters`` times. The program: epsilon W(x) - W(f(x)) - lambda(x) (c/r^2 - W(x))
    SOS with lambda SOS, so that (12) holds for the model on {V <= c}.

    Args:
        model: polynomial model rho~_p (its ``scale`` is the fit radius r).
        S: Lyapunov matrix S_p, (2, 2).
        epsilon: decrease rate of (12), in (0, 1).
        cap: largest level tried, (rad/s)^2.
        iters: SOS feasibility problems per phase (descent, then bisection).

    Returns:
        The level c, (rad/s)^2; 0.0 if no feasible level was found.
    """
    d = max(int(e[0] + e[1]) for e in model.exps)
    W = {(2, 0): float(S[0][0]), (1, 1): float(S[0][1] + S[1][0]), (0, 2): float(S[1][1])}
    level = cp.Parameter(nonneg=True)
    lam = sos_polynomial(monomial_exponents(d - 1, 1))
    p = poly_add(poly_scale(W, epsilon), poly_scale(quadratic_form(S, model.components()), -1.0),
                 poly_scale(lam, -level), poly_mul(lam, W))
    problem = cp.Problem(cp.Minimize(0), sos_constraints(p, monomial_exponents(d, 1)))

    def feasible(c: float) -> bool:
        level.value = c / model.scale**2
        return is_feasible(problem)

    if feasible(cap):
        return cap
    hi, lo = cap, 0.0
    for _ in range(iters):
        if feasible(hi / 4.0):
            lo = hi / 4.0
            break
        hi /= 4.0
    if lo == 0.0:
        return 0.0
    for _ in range(iters):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return float(lo)


def decrease_ratio(rho, Z, z_star, S) -> np.ndarray:
    """The decrease ratio of (12), V(rho(z)) / V(z), at the rows of Z.

    Args:
        rho: vectorised stride map, (n, 2) -> (n, 2), NaN rows where it fails.
        Z: states, (n, 2), rad/s (not z_star itself: V(z*) = 0).
        z_star: fixed point z*_p, (2,), rad/s.
        S: Lyapunov matrix S_p, (2, 2).

    Returns:
        Array (n,) of ratios (NaN where rho fails).
    """
    return lyapunov_value(rho(Z), z_star, S) / lyapunov_value(Z, z_star, S)


def sampling_recheck(rho, z_star, S, epsilon: float, level: float, n: int, rng, rounds: int,
                     shrink: float) -> tuple[float, float]:
    """Shrink ``level`` until n fresh samples of {V <= level} all satisfy (12) for the true map.

    Args:
        rho: vectorised true stride map, (n, 2) -> (n, 2), NaN rows where it fails.
        z_star: fixed point z*_p, (2,), rad/s.
        S: Lyapunov matrix S_p, (2, 2).
        epsilon: decrease rate of (12), in (0, 1).
        level: starting level, (rad/s)^2 (the SOS level).
        n: samples per round.
        rng: numpy Generator.
        rounds: rounds before giving up.
        shrink: factor in (0, 1) applied to the smallest V of the violating samples.

    Returns:
        (level, sampled max ratio); (0.0, NaN) if ``rounds`` rounds did not end violation-free.
    """
    for _ in range(rounds):
        if level <= 0.0:
            break
        Z = sample_sublevel(z_star, S, level, n, rng)
        v = lyapunov_value(Z, z_star, S)
        v_next = lyapunov_value(rho(Z), z_star, S)
        bad = ~(v_next <= epsilon * v)
        if not bad.any():
            return level, float(np.max(v_next / v))
        level = shrink * float(np.min(v[bad]))
    return 0.0, float("nan")


def estimate_region(rho, z_star, J, S, epsilon: float, *, degree: int, fit_radius: float,
                    n_fit: int, n_check: int, bisection_iters: int, check_rounds: int,
                    check_shrink: float, rng) -> RegionEstimate:
    """SOS level on a polynomial model of ``rho``, then the sampling re-check of the true ``rho``.

    Args:
        rho: vectorised true stride map rho_p, (n, 2) -> (n, 2), NaN rows where it fails.
        z_star: fixed point z*_p, (2,), rad/s.
        J: Jacobian d rho_p/dz at z*_p, (2, 2).
        S: Lyapunov matrix S_p, (2, 2).
        epsilon: decrease rate of (12), in (0, 1).
        degree: degree of the polynomial model.
        fit_radius: radius of the sampling disk around z*_p, rad/s.
        n_fit: samples of the true map for the model.
        n_check: samples per re-check round.
        bisection_iters: SOS problems per search phase.
        check_rounds: re-check rounds.
        check_shrink: shrink factor of the re-check, in (0, 1).
        rng: numpy Generator for every sample.

    Returns:
        The RegionEstimate; (11) holds with the quadratic bounds of S_p, (12) on {V_p <= c}.
    """
    z_star = np.asarray(z_star, dtype=float)
    Z = sample_disk(z_star, fit_radius, n_fit, rng)
    rho_Z = np.asarray(rho(Z), dtype=float)
    model = fit_polynomial_model(Z, rho_Z, z_star, J, fit_radius, degree)
    cap = float(np.min(np.linalg.eigvalsh(S))) * fit_radius**2
    failed = ~np.all(np.isfinite(rho_Z), axis=1)
    if failed.any():
        cap = min(cap, check_shrink * float(np.min(lyapunov_value(Z[failed], z_star, S))))
    c_sos = sos_level(model, S, epsilon, cap, bisection_iters)
    c, max_ratio = sampling_recheck(rho, z_star, S, epsilon, c_sos, n_check, rng, check_rounds,
                                    check_shrink)
    return RegionEstimate(cap=cap, c_sos=c_sos, c=c, max_ratio=max_ratio, fit_rms=model.rms)
