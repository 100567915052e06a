"""Bivariate least-squares fits on B_R (19): exactness, accuracy, bases, domain, serialisation."""

import json

import numpy as np
import pytest

from driftless.arcs.box import Box
from driftless.arcs.mesh import Mesh
from driftless.arcs.polyfit import PolyFit, design_matrix, exponents, fit_poly, n_terms
from driftless.errors import ConfigError, DomainError, DriftlessError

BOX = Box((2.2, 0.78), 0.05)
MESH = Mesh(BOX, 20)


def random_poly(degree, seed=0):
    """A random polynomial of total degree ``degree`` in the raw coordinates z (not scaled)."""
    c = np.random.default_rng(seed).normal(size=n_terms(degree))
    e = exponents(degree)
    return lambda Z: (Z[:, :1] ** e[:, 0] * Z[:, 1:] ** e[:, 1]) @ c


def fit(f, basis="monomial", degree=3, mesh=MESH):
    return fit_poly(mesh.nodes, f(mesh.nodes), basis=basis, degree=degree, box=mesh.box,
                    Z_check=mesh.check, y_check=f(mesh.check))


def inside_points(n=500, seed=1):
    return np.array(BOX.center) + BOX.radius * np.random.default_rng(seed).uniform(-1, 1, (n, 2))


def smooth(Z):
    return np.sin(3 * Z[:, 0]) * np.exp(Z[:, 1]) + 1.0 / (1.0 + Z[:, 0] * Z[:, 1])


def test_exponent_table_order_and_count():
    assert exponents(2).tolist() == [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [2, 0]]
    assert [n_terms(d) for d in (0, 3, 6)] == [1, 10, 28]


@pytest.mark.parametrize("basis", ["monomial", "chebyshev"])
@pytest.mark.parametrize("degree", [0, 3, 6])
def test_polynomial_of_sufficient_degree_is_reproduced(basis, degree):
    f = random_poly(degree)
    P = fit(f, basis, degree)
    Z = inside_points()
    scale = np.max(np.abs(f(Z)))
    assert np.max(np.abs(P(Z) - f(Z))) <= 1e-10 * scale
    assert P.train_max <= 1e-10 * scale and P.heldout_max <= 1e-10 * scale


def test_insufficient_degree_leaves_a_residual():
    P = fit(random_poly(4), "monomial", 3)
    assert P.heldout_max > 1e-6


@pytest.mark.parametrize("degree, bound", [(3, 1e-4), (6, 1e-8)])
def test_heldout_error_of_smooth_function_is_small_and_truthful(degree, bound):
    P = fit(smooth, "monomial", degree)
    assert P.heldout_max < bound
    Z = MESH.check
    assert np.max(np.abs(P(Z) - smooth(Z))) == pytest.approx(P.heldout_max, rel=1e-6)
    assert np.sqrt(np.mean((P(Z) - smooth(Z)) ** 2)) == pytest.approx(P.heldout_rms, rel=1e-6)


def test_higher_degree_is_more_accurate():
    errs = [fit(smooth, "chebyshev", d).heldout_max for d in (2, 4, 6)]
    assert errs[0] > 10 * errs[1] > 100 * errs[2]


@pytest.mark.parametrize("degree", [3, 6])
def test_chebyshev_and_monomial_agree(degree):
    a, b = fit(smooth, "monomial", degree), fit(smooth, "chebyshev", degree)
    Z = inside_points()
    assert np.max(np.abs(a(Z) - b(Z))) < 1e-11
    assert a.coefficients != b.coefficients  # genuinely different representations


def test_chebyshev_design_matrix_is_better_conditioned():
    U = (MESH.nodes - np.array(BOX.center)) / BOX.radius
    cond = {b: np.linalg.cond(design_matrix(b, 6, U[:, 0], U[:, 1])) for b in ("monomial", "chebyshev")}
    assert cond["chebyshev"] < cond["monomial"]


def test_scalar_path_equals_array_path():
    P = fit(smooth, "chebyshev", 5)
    Z = inside_points(20)
    assert np.allclose([P.value(*z) for z in Z], P(Z), rtol=0, atol=1e-14)
    assert P(Z[0]).shape == (1,)


def test_outside_domain_raises_naming_state_and_box():
    P = fit(smooth)
    z_out = np.array([[2.2, 0.78], [2.26, 0.78]])
    with pytest.raises(DomainError, match=r"z = \(2\.26, 0\.78\).*B_R.*\(2\.2, 0\.78\).*<= 0\.05"):
        P(z_out)
    with pytest.raises(DomainError, match="2.26"):
        P.value(2.26, 0.78)


def test_flag_and_off_modes():
    P = fit(smooth)
    Z = np.array([[2.2, 0.78], [2.26, 0.78], [2.2, 0.70]])
    values, inside = P(Z, check="flag")
    assert inside.tolist() == [True, False, False]
    assert np.isfinite(values[0]) and np.isnan(values[1:]).all()
    off = P(Z, check="off")
    assert np.isfinite(off).all() and off[0] == values[0]
    with pytest.raises(ConfigError, match="check"):
        P(Z, check="maybe")


def test_boundary_nodes_are_inside_within_tolerance():
    P = fit(smooth)
    corner = np.array([[2.2 + 0.05 * (1 + 1e-12), 0.78 - 0.05]])
    assert np.isfinite(P(corner)).all()


def test_to_dict_round_trip_through_json():
    P = fit(smooth, "chebyshev", 6)
    Q = PolyFit.from_dict(json.loads(json.dumps(P.to_dict())))
    assert Q == P
    Z = inside_points()
    assert np.array_equal(Q(Z), P(Z))


def test_from_dict_rejects_bad_data():
    d = fit(smooth).to_dict()
    with pytest.raises(ConfigError, match="coefficients"):
        PolyFit.from_dict({**d, "coefficients": d["coefficients"][:-1]})
    with pytest.raises(ConfigError, match="basis"):
        PolyFit.from_dict({**d, "basis": "legendre"})
    with pytest.raises(ConfigError, match="unknown key"):
        PolyFit.from_dict({**d, "colour": 1})
    with pytest.raises(ConfigError, match="radius"):
        PolyFit.from_dict({**d, "radius": -1.0})


def test_fit_rejects_bad_inputs():
    small = Mesh(BOX, 3)
    with pytest.raises(DriftlessError, match="at least 28 nodes"):
        fit(smooth, degree=6, mesh=small)
    y = smooth(MESH.nodes)
    y[3] = np.nan
    with pytest.raises(DriftlessError, match="non-finite"):
        fit_poly(MESH.nodes, y, basis="monomial", degree=3, box=BOX, Z_check=MESH.check,
                 y_check=smooth(MESH.check))
    with pytest.raises(DomainError):
        fit_poly(MESH.nodes + 1.0, y, basis="monomial", degree=3, box=BOX, Z_check=MESH.check,
                 y_check=smooth(MESH.check))
    line = np.column_stack([np.linspace(2.16, 2.24, 50), np.full(50, 0.78)])  # rank deficient
    with pytest.raises(DriftlessError, match="rank deficient"):
        fit_poly(line, smooth(line), basis="monomial", degree=2, box=BOX, Z_check=MESH.check,
                 y_check=smooth(MESH.check))


def test_batched_evaluation_is_fast():
    """Loose guard (the target is >= 1e6 states/s; this allows a 10x slower, shared machine)."""
    import time
    P = fit(smooth, "monomial", 6)
    Z = inside_points(200_000)
    t = time.perf_counter()
    P(Z)
    assert time.perf_counter() - t < 2.0
