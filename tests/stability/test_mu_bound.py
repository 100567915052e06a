"""mu_bound: the S-procedure upper bound of mu(kappa) of Theorem 1, used in the dwell-time bound (13).

The set is D minus N(kappa) = {kappa <= V_p <= c_p for every p}, the one the sampled estimate
``mu`` uses. mu_bound adds a margin of 1e-6 relative plus 1e-9 to the SDP's optimum before
checking its certificate, so in the exact cases it is within exact (1 + 1e-6) + 1e-9 plus the
SDP solver's tolerance (~1e-8 relative), i.e. within ~1.01e-6 relative, not strictly 1e-6.
"""

import math
import time

import numpy as np
import pytest

from driftless.stability.dwell import mu, mu_bound
from driftless.stability.lyapunov import bounding_box, lyapunov_matrix, spectral_radius
from driftless.stability.sets import sublevel_values

MARGIN_REL, MARGIN_ABS = 1e-6, 1e-9


SOLVER_TOL = 1e-8  # Clarabel's default gap tolerance, also covers the certificate repair


def within_margin(bound, exact):
    """exact <= bound <= exact (1 + 1e-6) + 1e-9, plus the SDP solver's tolerance."""
    return exact <= bound <= exact * (1 + MARGIN_REL + SOLVER_TOL) + MARGIN_ABS


def random_instance(seed, anisotropic=False):
    """Three fixed points within 0.03 rad/s of (2.2, 0.4), S_p from random Schur-stable
    Jacobians, levels c_p 1.2-3x the largest V_p between fixed points (so D holds all three),
    kappa 1-30 % of min c_p."""
    rng = np.random.default_rng(seed)
    base = np.array([2.2, 0.4])
    zs = [base + 0.03 * rng.uniform(-1, 1, 2) for _ in range(3)]
    Ss = []
    while len(Ss) < 3:
        J = rng.uniform(-1, 1, (2, 2)) if anisotropic else rng.uniform(-0.6, 0.6, (2, 2))
        r = spectral_radius(J)
        if (0.9 < r < 0.98) if anisotropic else (r < 0.9):
            Ss.append(lyapunov_matrix(J))
    spread = max(float((zq - zp) @ S @ (zq - zp)) for zp, S in zip(zs, Ss) for zq in zs)
    c = spread * rng.uniform(1.2, 3.0, 3)
    kappa = float(np.min(c)) * rng.uniform(0.01, 0.3)
    return kappa, zs, Ss, c


def grid_max(kappa, zs, Ss, c, n=800):
    """Brute-force max of V_i / V_j on a grid of the bounding box of D (a lower estimate)."""
    lo = np.max([bounding_box(z, S, ci)[0] for z, S, ci in zip(zs, Ss, c)], axis=0)
    hi = np.min([bounding_box(z, S, ci)[1] for z, S, ci in zip(zs, Ss, c)], axis=0)
    x, y = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    V = sublevel_values(np.stack([x.ravel(), y.ravel()], -1), zs, Ss)
    V = V[:, np.all((V <= np.asarray(c)[:, None]) & (V >= kappa), axis=0)]
    P = len(zs)
    return max(float(np.max(V[i] / V[j])) for i in range(P) for j in range(P) if i != j)


CASES = [(seed, False) for seed in range(6)] + [(100 + seed, True) for seed in range(6)]


@pytest.mark.parametrize("seed,anisotropic", CASES)
def test_bound_is_above_the_sampled_estimate_and_not_loose(seed, anisotropic):
    kappa, zs, Ss, c = random_instance(seed, anisotropic)
    est = mu(kappa, zs, Ss, c, 40000, np.random.default_rng(seed))
    grid = grid_max(kappa, zs, Ss, c)
    bound = mu_bound(kappa, zs, Ss, c)
    assert est > 1 and grid > 1  # D minus N(kappa) is not empty
    assert bound >= est
    assert bound >= grid
    assert bound <= 1.5 * est  # (d) measured: <= 1.006 x the estimate on these instances


from tests.stability.test_dwell_sets import KAPPA, LEVELS_D, SS, Z_STARS  # noqa: E402  (the same fixture)


def test_bound_on_the_dwell_sets_fixture():
    est = mu(KAPPA, Z_STARS, SS, LEVELS_D, 40000, np.random.default_rng(0))
    bound = mu_bound(KAPPA, Z_STARS, SS, LEVELS_D)
    assert est <= bound <= 1.5 * est


# the shipped certificate (Pipeline(RunConfig.load()).certificate, kappa = 0.0002), copied from its
# cached artifact; its mu is the sampled estimate of dwell.mu
SHIPPED_Z = [np.array([2.21939415889884, 0.40583106627318394]),
             np.array([2.21213877287796, 0.4030858763229528]),
             np.array([2.2505844567975353, 0.41295278941325714])]
SHIPPED_S = [np.array([[1.0119460676209289, 0.004137274567093143],
                       [0.004137274567093143, 1.0014573256373636]]),
             np.array([[1.01328810019038, 0.004747915084148633],
                       [0.004747915084148633, 1.0017264394978516]]),
             np.array([[1.0125933727181777, 0.007176431776394343],
                       [0.007176431776394343, 1.004121234626536]])]
SHIPPED_C = np.array([0.005973608393747912, 0.005943778003161461, 0.0054236633056033])
SHIPPED_MU = 14.658637883986414


def test_bound_on_the_shipped_certificate():
    bound = mu_bound(0.0002, SHIPPED_Z, SHIPPED_S, SHIPPED_C)
    assert bound >= SHIPPED_MU
    assert bound <= 1.5 * SHIPPED_MU
    assert bound == pytest.approx(SHIPPED_MU, rel=1e-5)  # measured 1.0000010 x


def test_concentric_identical_ellipses_give_one():
    z = np.array([2.2, 0.4])
    S = lyapunov_matrix(np.array([[0.3, 0.2], [0.0, 0.5]]))
    bound = mu_bound(1e-4, [z, z, z], [S, S, S], [0.01, 0.012, 0.009])
    assert within_margin(bound, 1.0)


@pytest.mark.parametrize("a,b", [(1.3, 2.9), (5.0, 0.7), (1.0, 1.0)])
def test_concentric_circles_give_the_ratio_of_their_scales(a, b):
    z = np.array([2.2, 0.4])
    bound = mu_bound(1e-4, [z, z], [a * np.eye(2), b * np.eye(2)], [0.01, 0.02])
    assert within_margin(bound, max(a / b, b / a))


def test_one_primitive_gives_one():
    assert mu_bound(KAPPA, Z_STARS[:1], SS[:1], LEVELS_D[:1]) == 1.0


def test_no_bound_is_inf():
    # kappa = 0: z*_j lies in D minus N(0) where V_j = 0 < V_i, the ratio is unbounded and the SDP
    # infeasible
    assert mu_bound(0.0, Z_STARS, SS, LEVELS_D) == math.inf


def test_bound_does_not_increase_with_kappa():
    # D minus N(kappa) shrinks as kappa grows, and so does the S-procedure's feasible set
    kappas = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3]
    bounds = [mu_bound(k, Z_STARS, SS, LEVELS_D) for k in kappas]
    assert all(b2 <= b1 * (1 + 1e-5) for b1, b2 in zip(bounds, bounds[1:]))


def test_three_primitives_take_under_a_few_seconds():
    mu_bound(KAPPA, Z_STARS, SS, LEVELS_D)  # warm the imports
    t0 = time.perf_counter()
    mu_bound(KAPPA, Z_STARS, SS, LEVELS_D)
    assert time.perf_counter() - t0 < 5.0  # measured ~0.1 s
