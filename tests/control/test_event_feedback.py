"""The event-based stride law (control.event_feedback): LQR on the linearised stride map."""

import dataclasses

import numpy as np
import pytest

from driftless.control.bezier import bezier_np
from driftless.control.event_feedback import bump_directions, design_event_feedback, shifted_alpha
from driftless.control.stride_map import StrideMap
from driftless.control.surface import build_surface
from driftless.errors import ConfigError
from driftless.gaits import load_library
from tests.walkers import model_walker


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def law(model, lib):
    return design_event_feedback(model, lib.gaits, lib.fixed_points, r_weight=0.1, max_delta=0.1)


def test_zero_deviation_gives_zero_correction_and_the_same_gait(law, lib):
    for g, z in zip(lib.gaits, lib.fixed_points):
        assert np.all(law.correction(g.name, z) == 0.0)
        assert law.adjust(g, z) is g


def test_the_bumps_keep_the_surface_and_the_end_slopes(model, lib):
    """Only alpha[:, 2..M-2] move: h_d and dh_d/ds at s = 0 and s = 1 are unchanged, so S cap Z
    (postures, velocities, impact) is the open-loop library's."""
    g = lib.gaits[0]
    a = shifted_alpha(g.alpha, np.linspace(-0.1, 0.1, 7))
    assert np.any(a != g.alpha)
    for s in (0.0, 1.0):
        for k in (0, 1):
            assert np.allclose(bezier_np(a, s, k), bezier_np(g.alpha, s, k), atol=1e-14)
    s0, s1 = build_surface(model, g), build_surface(model, dataclasses.replace(g, alpha=a))
    for f in ("q_minus", "A_minus", "q_plus", "D", "theta_plus", "theta_minus"):
        assert np.allclose(getattr(s0, f), getattr(s1, f), atol=1e-12), f


def test_the_fixed_points_stay_and_the_closed_map_contracts_faster(model, law, lib):
    """z*_p is a fixed point of the closed stride map (rho(z, delta(z)) = z at z*), and the
    linearised closed map A - B K has a smaller spectral radius than A (what LQR is for); B agrees
    with a finite difference of the real map in a random bump direction."""
    rng = np.random.default_rng(3)
    for g, z, fb in zip(lib.gaits, lib.fixed_points, law.laws):
        sm = StrideMap(model, law.adjust(g, z), lib.steps_per_step)
        assert np.max(np.abs(sm.rho(z) - z)) < 1e-9
        assert fb.closed_radius < fb.open_radius
        d = rng.uniform(0.5, 1.0, 7) * 1e-4  # one sign: no cancellation between bumps
        moved = StrideMap(model, dataclasses.replace(g, alpha=shifted_alpha(g.alpha, d)), lib.steps_per_step)
        assert np.allclose(moved.rho(z) - sm.rho(z), fb.B @ d, rtol=2e-2, atol=1e-9)


def test_the_law_reduces_the_deviation_of_the_next_stride(model, law, lib):
    """From a perturbed z, one closed stride lands nearer z* than one open stride (the reduced map)."""
    g, z = lib.gaits[0], lib.fixed_points[0]
    z0 = z + np.array([0.05, -0.02])
    open_ = StrideMap(model, g, lib.steps_per_step).rho(z0)
    closed = StrideMap(model, law.adjust(g, z0), lib.steps_per_step).rho(z0)
    assert np.linalg.norm(closed - z) < np.linalg.norm(open_ - z)


def test_corrections_are_clipped(law, lib):
    g, z = lib.gaits[0], lib.fixed_points[0]
    d = law.correction(g.name, z + np.array([50.0, -50.0]))
    assert np.max(np.abs(d)) == pytest.approx(law.max_delta)


def test_the_full_order_model_runs_the_law_and_stays_on_the_orbit(model, lib, law):
    """On the orbit the law does nothing (the stride equals the open-loop one exactly); from a
    perturbed state it changes the stride."""
    fo_fb, fo = model_walker(model, feedback=law), model_walker(model)
    g, z = lib.gaits[0], lib.fixed_points[0]
    a, b = fo.stride_from(g, fo.reset(g, z)), fo_fb.stride_from(g, fo_fb.reset(g, z))
    assert np.array_equal(a.z_next, b.z_next)
    zp = z + np.array([0.05, 0.0])
    a, b = fo.stride_from(g, fo.reset(g, zp)), fo_fb.stride_from(g, fo_fb.reset(g, zp))
    assert np.linalg.norm(b.z_next - z) < np.linalg.norm(a.z_next - z)


def test_bad_settings_are_refused(model, lib, law):
    with pytest.raises(ConfigError, match="degree >= 4"):
        bump_directions(3)
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ConfigError, match="r_weight"):
            design_event_feedback(model, lib.gaits[:1], lib.fixed_points[:1], r_weight=bad)
    with pytest.raises(ConfigError, match="max_delta"):
        design_event_feedback(model, lib.gaits[:1], lib.fixed_points[:1], max_delta=0.0)
    with pytest.raises(ConfigError, match="no law for primitive"):
        law.adjust(dataclasses.replace(lib.gaits[0], name="R9"), lib.fixed_points[0])
    law = design_event_feedback(model, lib.gaits[:1], lib.fixed_points[:1])
    with pytest.raises(ConfigError, match="no law for primitive"):
        law.correction("R9", lib.fixed_points[0])
