"""HZD controller, zero dynamics and stride maps (paper (4)-(9), (14)-(15); DESIGN §3-§4)."""

import numpy as np
import pytest

from driftless.control.gait import GaitParams
from driftless.control.stride_map import StrideMap
from driftless.errors import GaitFailure
from driftless.gaits import load_library
from tests.walkers import model_walker

ACCURATE = 320  # RK4 steps per step for the checks against the full-order model (error ~1e-10)


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def full(model):
    """Full-order reference: Pinocchio dynamics and the Python IO-linearising controller."""
    return model_walker(model, rtol=1e-11, atol=1e-12, n_samples=40, backend="pinocchio")


@pytest.fixture(scope="module")
def accurate_maps(model, lib):
    return [StrideMap(model, g, ACCURATE) for g in lib.gaits]


def test_reference_straight_gait_matches_prototype(model, pf01k):
    """Same conventions as the prototype: z* and eigenvalues agree to ~1e-6 (DESIGN §2)."""
    gait, ref = pf01k
    sm = StrideMap(model, gait, ACCURATE)
    z = sm.fixed_point(ref["straight"]["z_star"])
    assert np.max(np.abs(z - ref["straight"]["z_star"])) < 1e-6
    ev = np.sort(np.abs(np.linalg.eigvals(sm.jacobian(z))))
    assert ev[-1] == pytest.approx(ref["straight"]["stride_eigs"][0], abs=1e-6)
    assert sm.surface.theta_plus == pytest.approx(gait.alpha is not None and ref["base"]["theta_plus"], abs=1e-12)
    r = sm(z)
    assert [r.dX, r.dY] == pytest.approx(ref["straight"]["dXY_stride_in_start_pelvis_heading_frame"], abs=1e-6)
    assert r.duration == pytest.approx(ref["straight"]["stride_time"], abs=1e-6)


@pytest.mark.parametrize("p", [0, 1])
def test_hybrid_invariance_and_full_vs_reduced(model, lib, full, accurate_maps, p):
    """From S cap Z the full closed loop keeps |y| < 1e-8 and agrees with rho_p to 1e-7."""
    gait, sm = lib.gaits[p], accurate_maps[p]
    zs = np.array(lib.reports[p].z_star)
    for dz in ([0.0, 0.0], [0.02, -0.006], [-0.015, 0.004]):
        z0 = zs + np.array(dz)
        out = full.stride_from(gait, full.reset(gait, z0, (0.3, -0.2, 0.4)))
        red = sm(z0)
        assert out.max_abs_y < 1e-8
        assert np.max(np.abs(out.z_next - red.z_next) / np.abs(red.z_next)) < 1e-7
        assert out.dq1 == pytest.approx(red.dq1, abs=1e-7)
        assert out.dXY == pytest.approx([red.dX, red.dY], rel=1e-7, abs=1e-8)


def test_compiled_closed_loop_equals_pinocchio(model, lib, full):
    """The compiled full-order closed loop (CasADi RNEA, symbolic u*) against the reference."""
    fast = model_walker(model, rtol=1e-11, atol=1e-12, n_samples=40, backend="compiled")
    gait = lib.gaits[2]
    st = full.reset(gait, np.array(lib.reports[2].z_star) + [0.01, 0.003], (1.0, 2.0, -0.5))
    a, b = full.stride_from(gait, st), fast.stride_from(gait, st)
    assert np.allclose(a.z_next, b.z_next, atol=1e-9)
    assert np.allclose(a.com_end, b.com_end, atol=1e-9)
    assert b.max_abs_y < 1e-8


def test_yaw_equivariance(model, lib, full):
    """(8)-(9): a constant added to q1 changes neither z[k+1] nor (dX, dY); the world displacement
    rotates by that angle."""
    gait = lib.gaits[1]
    z0 = np.array(lib.reports[1].z_star) + [0.01, 0.0]
    a = full.stride_from(gait, full.reset(gait, z0, (0.0, 0.0, 0.0)))
    b = full.stride_from(gait, full.reset(gait, z0, (0.0, 0.0, 1.1)))
    assert np.allclose(a.z_next, b.z_next, atol=1e-9)
    assert np.allclose(a.dXY, b.dXY, atol=1e-9)
    c, s = np.cos(1.1), np.sin(1.1)
    d = a.com_end - a.com_start
    assert np.allclose(b.com_end - b.com_start, [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]], atol=1e-9)


def test_symmetric_gait_walks_straight(model, lib, full):
    """beta = 0: dq1 = 0 at the fixed point and the CoM advances along one line, stride after stride
    (dY in the heading frame need not vanish: the yaw oscillates within a stride)."""
    gait = lib.gaits[0]
    sm = StrideMap(model, gait, ACCURATE)
    z = sm.fixed_point(lib.reports[0].z_star)
    assert abs(sm(z).dq1) < 1e-10
    full.reset(gait, z, (0.0, 0.0, 0.0))
    walk = [full.stride(gait) for _ in range(3)]
    pts = np.array([walk[0].com_start[:2]] + [o.com_end[:2] for o in walk])
    d = pts[1:] - pts[:-1]
    cross = d[1:, 0] * d[:-1, 1] - d[1:, 1] * d[:-1, 0]
    assert np.max(np.abs(cross)) < 1e-7
    assert np.linalg.norm(d[0]) == pytest.approx(np.linalg.norm(d[1]), abs=1e-7)


def test_yaw_momentum_is_conserved_over_a_step(model, lib):
    """M[0, :] qd is an integral of the single-support zero dynamics: equal just after the impact
    and just before the next one."""
    sm = StrideMap(model, lib.gaits[1], ACCURATE)
    s = sm.surface
    z = np.array(lib.reports[1].z_star)
    zn, meta, _ = sm._raw(z)
    q_start = s.q_plus.copy()
    sig_start = model.mass_matrix(q_start)[0] @ (s.D @ z)
    sig_end = model.mass_matrix(s.q_minus)[0] @ (s.A_minus @ meta[4:6])
    assert sig_end == pytest.approx(sig_start, rel=1e-6)


def test_rk4_converges(model, lib):
    zs = np.array(lib.reports[0].z_star)
    vals = [StrideMap(model, lib.gaits[0], n).rho(zs) for n in (20, 40, 80)]
    e1, e2 = np.abs(vals[0] - vals[2]).max(), np.abs(vals[1] - vals[2]).max()
    assert e2 < e1 / 8  # fourth order: ~16x per halving


def test_bad_gait_is_a_failure(model, lib):
    base = lib.base
    with pytest.raises(GaitFailure, match="no_impact"):
        StrideMap(model, GaitParams(base.alpha, base.theta_minus + 0.2))
    sm = StrideMap(model, lib.gaits[0])
    with pytest.raises(GaitFailure) as e:
        sm(np.array(lib.reports[0].z_star) * [1.0, 0.2])  # far too slow: theta stops increasing
    assert e.value.kind in {"theta_monotonic", "normal_force", "clearance", "friction", "impact_friction"}
    batch = sm.batch(np.array([lib.reports[0].z_star, np.array(lib.reports[0].z_star) * [1.0, 0.2]]))
    assert batch.ok.tolist() == [True, False]
    assert np.isnan(batch.l[1])


def test_full_order_detects_a_fall(model, lib):
    """With much too little friction the full-order step fails with a typed friction failure."""
    weak = model_walker(model, friction=0.05, rtol=1e-8, atol=1e-9)
    gait = lib.gaits[0]
    with pytest.raises(GaitFailure) as e:
        weak.stride_from(gait, weak.reset(gait, lib.reports[0].z_star))
    assert e.value.kind in {"friction", "impact_friction"}


def test_stride_with_a_genuine_right_stance_model(model, lib, full):
    """The right step simulated with a genuine right-stance model (hip offset flipped) in world
    coordinates, no mirrored frame: same CoM path end, heading and z as the mirrored bookkeeping."""
    from driftless.control.hzd import IOLinearizingController, StepOutputs, theta_of
    from driftless.model.chain import MIRROR_SIGNS
    from driftless.model.impact import impact
    from driftless.model.robot import BipedModel
    from driftless.model.simulate import pinocchio_dynamics, simulate_phase

    gait = lib.gaits[1]
    z0 = np.array(lib.reports[1].z_star) + [0.01, -0.004]
    start = full.reset(gait, z0, (0.5, -1.0, 0.7))
    ref = full.stride_from(gait, start)
    frame_left, rec_left = ref.records[1]  # the left step, world frame not mirrored
    q, qd = rec_left.q_end, rec_left.qd_end
    imp = impact(model, q, qd)
    F = np.diag(MIRROR_SIGNS)
    qR, qdR = F @ imp.q, F @ imp.qd  # genuine right-stance coordinates
    p_right = frame_left.point(imp.swing_toe)  # world position of the new stance toe
    right = BipedModel(model.params, side=-1)
    out = StepOutputs.after_impact(gait, full.law.surface(gait), imp.q, imp.qd, -1.0)
    ctrl = IOLinearizingController(out, full.law.kp, full.law.kd)

    def control_right(qq, vv, M, h):  # the right-stance law: the left law read in mirrored coordinates
        return F[2:, 2:] @ ctrl(F @ qq, F @ vv, F @ M @ F, F @ h)
    dyn = pinocchio_dynamics(right, control_right)
    half = 0.5 * (out.theta_plus + out.theta_minus)
    r1 = simulate_phase(right, qR, qdR, dyn, stop=lambda x: theta_of(x) - out.theta_c,
                        touchdown_ok=lambda x: False, rtol=1e-11, atol=1e-12)
    r2 = simulate_phase(right, r1.q_end, r1.qd_end, dyn, r1.t_end, touchdown_ok=lambda x: theta_of(x) > half,
                        rtol=1e-11, atol=1e-12)
    com_end = p_right + right.com(r2.q_end)
    assert np.allclose(com_end, ref.com_end, atol=1e-8)
    assert right.heading(r2.q_end) == pytest.approx(ref.heading_end, abs=1e-8)
    z_right = np.array([-r2.qd_end[0], -r2.qd_end[1] - r2.qd_end[3] / 2])  # back to model coordinates
    assert np.allclose(z_right, ref.z_next, atol=1e-8)
