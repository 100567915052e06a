"""FitConfig, fit_awaf and build_awaf (Section IV-C, V-A)."""

import numpy as np
import pytest

from driftless.arcs.box import Box
from driftless.arcs.fit import PAPER_FIT, FitConfig, build_awaf, fit_awaf
from driftless.arcs.mesh import Mesh, sample_mesh
from driftless.arcs.synthetic import AnalyticArcs
from driftless.errors import ConfigError, DriftlessError


def test_defaults_and_the_papers_mode():
    c = FitConfig()
    c.validate()
    assert (c.mesh_n ** 2, c.R, c.basis, c.degrees) == (400, 0.05, "chebyshev", (8, 12, 10, 12))
    assert FitConfig.from_dict(c.to_dict()) == c
    assert (PAPER_FIT.basis, PAPER_FIT.degrees) == ("monomial", (3, 6, 3, 5))


@pytest.mark.parametrize("field, value", [
    ("mesh_n", 1), ("mesh_n", 20.0), ("mesh_n", True), ("R", 0.0), ("R", -0.05), ("R", float("inf")),
    ("R", "0.05"), ("basis", "legendre"), ("degrees", (3, 6, 3)), ("degrees", (3, 6, 3, -1)),
    ("degrees", (3, 6.0, 3, 5)), ("degrees", (3, 13, 3, 5)),
])
def test_bad_values_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field) as info:
        FitConfig(**{field: value}).validate()
    assert info.value.field == field


def test_degrees_too_high_for_the_mesh():
    with pytest.raises(ConfigError, match="degrees"):
        FitConfig(mesh_n=5, degrees=(3, 6, 3, 5)).validate()  # 28 coefficients > 25 nodes


def test_from_dict_rejects_unknown_keys_and_prefixes():
    with pytest.raises(ConfigError, match="unknown key"):
        FitConfig.from_dict({"mesh": 20})
    with pytest.raises(ConfigError, match="basis"):
        FitConfig.from_dict({"basis": "hermite"})


def test_fit_uses_the_configured_degrees_and_basis(mesh_values):
    awaf = fit_awaf(mesh_values, FitConfig(basis="chebyshev", degrees=(2, 4, 1, 3)))
    assert [f.degree for f in awaf.fits[0]] == [2, 2, 4, 1, 3]
    assert all(f.basis == "chebyshev" for fp in awaf.fits for f in fp)
    # degree 1 for the (non-linear) stride length leaves a visible held-out error
    assert awaf.fits[0][3].heldout_max > 1e-5


def test_fit_refuses_or_drops_mesh_nodes_where_the_robot_falls():
    box = Box((2.2, 0.78), 0.05)
    falls = AnalyticArcs(fall_radius=0.045)
    mv = sample_mesh(falls, Mesh(box, 10), ("R1", "R2", "R3"), progress=False)
    with pytest.raises(DriftlessError, match=r"R1: the exact map fails at \d+ mesh nodes.*shrink R"):
        fit_awaf(mv, FitConfig(mesh_n=10, basis="monomial", degrees=(3, 6, 3, 5), infeasible="error"))
    awaf = fit_awaf(mv, FitConfig(mesh_n=10, basis="monomial", degrees=(3, 6, 3, 5), infeasible="drop"))
    inner = np.array([[2.21, 0.79], [2.19, 0.775]])
    exact = falls(0, inner)
    assert np.allclose(awaf.batch(0, inner).l, exact.l, atol=1e-4)


def test_build_awaf_centres_the_box_on_the_fixed_points():
    exact = AnalyticArcs(fixed_points=((2.20, 0.78), (2.24, 0.80), (2.18, 0.76)))
    awaf = build_awaf(exact, exact.fixed_points, FitConfig(mesh_n=8, basis="monomial", degrees=(3, 6, 3, 5)), progress=False).awaf
    assert np.allclose(awaf.box.center, np.mean(exact.fixed_points, axis=0)) and awaf.box.radius == 0.05
    smaller = build_awaf(exact, exact.fixed_points, FitConfig(mesh_n=8, basis="monomial", degrees=(3, 6, 3, 5)), R=0.04, progress=False).awaf
    assert smaller.box.radius == 0.04
    with pytest.raises(ConfigError, match="does not contain every fixed point"):
        build_awaf(exact, exact.fixed_points, FitConfig(mesh_n=8, basis="monomial", degrees=(3, 6, 3, 5)), R=0.02, progress=False)


class _TinyTrappingSet:
    """A certificate stand-in whose M-bar is a disk of radius 0.004 around the centroid: far fewer
    mesh nodes lie within one spacing of it than a degree-12 fit has coefficients."""

    def __init__(self, zs):
        self.z_stars = [np.asarray(z, float) for z in zs]
        self.primitives = self.z_stars
        self.centre = np.mean(zs, axis=0)
        self.kappa, self.R = 0.0002, 0.05

    def in_Mbar(self, Z):
        return np.linalg.norm(np.asarray(Z) - self.centre, axis=1) <= 0.004

    def boundary(self, p, which="M", n=90):
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return self.centre + 0.004 * np.column_stack([np.cos(t), np.sin(t)])


def test_fit_near_a_small_trapping_set_widens_until_it_has_enough_nodes():
    from driftless.arcs.fit import NODES_PER_COEFFICIENT
    from driftless.arcs.polyfit import n_terms
    exact = AnalyticArcs(fixed_points=((2.20, 0.78), (2.201, 0.781), (2.199, 0.779)))
    cfg = FitConfig()
    build = build_awaf(exact, exact.fixed_points, cfg, progress=False, certificate=_TinyTrappingSet(exact.fixed_points))
    need = NODES_PER_COEFFICIENT * n_terms(max(cfg.degrees))
    assert all(n >= need for n in build.nodes_in_fit.values()) and all(n < 400 for n in build.nodes_in_fit.values())
    Z = _TinyTrappingSet(exact.fixed_points).boundary(0)
    assert np.allclose(build.awaf.batch(1, Z).l, exact(1, Z).l, atol=1e-6)
