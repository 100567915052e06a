"""The model walker: a plant that is not the model runs the compiled closed loop with its
parameters as an input, and equals the reference (SciPy's DOP853 on Pinocchio's dynamics under
the controller's compiled u*) to 1e-9."""

import numpy as np
import pytest

from driftless.control.symbolic import N_PARAMS, param_vector, rnea, symbolic_chain
from driftless.gaits import load_library
from driftless.model.params import perturbed
from driftless.walk import ExecConfig, WalkerSpec

LIB = load_library()
TIGHT = ExecConfig(rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("seed,p", [(1, 0), (2, 1), (3, 2)])
def test_a_perturbed_plant_runs_compiled_and_equals_the_reference(seed, p):
    plant = perturbed(LIB.robot, 0.05, 0.02, np.random.default_rng(seed))
    fast = WalkerSpec(LIB.robot, TIGHT, samples=0).with_plant(plant).build()
    ref = WalkerSpec(LIB.robot, TIGHT, samples=0, backend="pinocchio").with_plant(plant).build()
    g = LIB.gaits[p]
    st = fast.reset(g, LIB.fixed_points[p] + [0.01, -0.003])
    a, b = fast.stride_from(g, st), ref.stride_from(g, st)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-9 and np.max(np.abs(a.com_end - b.com_end)) < 1e-9
    assert a.duration == pytest.approx(b.duration, abs=1e-9)
    nominal = WalkerSpec(LIB.robot, TIGHT, samples=0).build()
    assert np.max(np.abs(nominal.stride_from(g, st).z_next - a.z_next)) > 1e-4  # the plant is another robot


def test_the_symbolic_chain_is_the_numeric_one_at_the_robots_numbers():
    """RNEA with the parameters as symbols, evaluated at a robot's vector, equals the numeric
    chain's, torques and ground force, at random states."""
    import casadi as ca
    from driftless.model.robot import BipedModel
    plant = perturbed(LIB.robot, 0.2, 0.1, np.random.default_rng(7))
    q, qd, qdd, theta = ca.SX.sym("q", 9), ca.SX.sym("qd", 9), ca.SX.sym("qdd", 9), ca.SX.sym("t", N_PARAMS)
    sym = ca.Function("s", [q, qd, qdd, theta], list(rnea(symbolic_chain(theta), q, qd, qdd)))
    num = ca.Function("n", [q, qd, qdd], list(rnea(BipedModel(plant).chain, q, qd, qdd)))
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = [rng.uniform(-0.5, 0.5, 9), rng.normal(size=9), rng.normal(size=9)]
        for a, b in zip(sym(*x, param_vector(plant)), num(*x)):
            assert np.allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-12)
    assert len(param_vector(plant)) == N_PARAMS == 19  # every number of RobotParams


def _pushed_cop(spec: WalkerSpec, impulse, phase: float) -> float:
    """The largest |u3| / F_z (m) of a walk of R1 pushed in its first step, over two strides."""
    from driftless.walk.push import Push
    w = spec.build()
    g = LIB.gaits[0]
    w.reset(g, LIB.fixed_points[0])
    cop = 0.0
    for k in range(2):
        out = w.stride(g, Push(0, phase, impulse) if k == 0 else None)
        cop = max([cop] + [float(np.max(np.abs(r.u[:, 0]) / r.grf[:, 2])) for _, r in out.records])
    return cop


def test_the_stance_foot_clips_the_ankle_roll_torque_to_its_plate():
    """A forward push of 2 N s at the step's start asks u3 for a centre of pressure of about 0.2 m;
    the plate gives 0.06 m: the compiled loop and the Pinocchio reference both clip u3 there, and
    agree; with a foot of 0.5 m (beyond what [execute] accepts, so built directly) the same walk
    leans on more than the plate (the clip is not vacuous), and the unpushed orbit never touches
    the limit (the clip leaves it unchanged). (The PD terms alone take the push here: the reaction
    within the step, ``control.reaction``, is off.)"""
    from driftless.control.reaction import RecoveryConfig
    from driftless.model.mjcf import PLATE_HALF_M
    off = RecoveryConfig(enabled=False)
    spec = WalkerSpec(LIB.robot, ExecConfig(), samples=0, recovery=off)
    assert _pushed_cop(spec, (2.0, 0.0), 0.0) <= PLATE_HALF_M * (1 + 1e-9)
    wide = WalkerSpec(LIB.robot, ExecConfig(), samples=0, recovery=off).build()
    wide.max_cop = 0.5
    try:
        g = LIB.gaits[0]
        wide.reset(g, LIB.fixed_points[0])
        from driftless.walk.push import Push
        out = wide.stride(g, Push(0, 0.0, (2.0, 0.0)))
        assert max(float(np.max(np.abs(r.u[:, 0]) / r.grf[:, 2])) for _, r in out.records) > 0.15
        wide.reset(g, LIB.fixed_points[0])
        assert max(float(np.max(np.abs(r.u[:, 0]) / r.grf[:, 2])) for _, r in wide.stride(g).records) < 0.05
    finally:
        wide.max_cop = PLATE_HALF_M
    st = spec.build().reset(LIB.gaits[0], LIB.fixed_points[0])
    from driftless.walk.push import Push
    push = Push(0, 0.0, (2.0, 0.0))
    a = WalkerSpec(LIB.robot, TIGHT, samples=0, recovery=off).build().stride_from(LIB.gaits[0], st, push)
    b = WalkerSpec(LIB.robot, TIGHT, samples=0, backend="pinocchio", recovery=off).build().stride_from(LIB.gaits[0],
                                                                                                       st, push)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-8


def _peak_torque(walker, push, strides: int = 2) -> float:
    """The largest |u_i| (N m) of a walk of R1 pushed in its first step."""
    g = LIB.gaits[0]
    walker.reset(g, LIB.fixed_points[0])
    peak = 0.0
    for k in range(strides):
        out = walker.stride(g, push if k == 0 else None)
        peak = max([peak] + [float(np.max(np.abs(r.u))) for _, r in out.records])
    return peak


def test_the_motors_hold_every_torque_within_their_limit():
    """R1 pushed forward by 10 N s at 3/8 of its step walks on with the motors the MJCF writes
    (150 N m), and the same walk with unlimited motors asks for more than they give (the clip is
    not vacuous; about 170 N m, at the swing hip pitch). The unpushed orbit (its peak about 22 N m)
    is the same with the limit and without it, bit for bit. Where the limit binds (20 N m, built
    through ``[execute] max_torque_nm``) the compiled loop and the Pinocchio reference clip alike,
    and no torque passes it."""
    from driftless.model.mjcf import TORQUE_LIMIT_NM
    from driftless.walk.push import Push
    push = Push(0, 3 / 8, (10.0, 0.0))
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=0).build()  # (specs memoise: one walker, its limit lifted below)
    assert w.max_torque == TORQUE_LIMIT_NM == 150.0
    assert _peak_torque(w, push) <= TORQUE_LIMIT_NM * (1 + 1e-12)
    g = LIB.gaits[0]
    st = w.reset(g, LIB.fixed_points[0])
    orbit = w.stride_from(g, st)
    try:
        w.max_torque = 1e9
        w._predictor = None  # the predictions' motors are the walker's
        assert _peak_torque(w, push) > 1.05 * TORQUE_LIMIT_NM
        unlimited = w.stride_from(g, st)
    finally:
        w.max_torque, w._predictor = TORQUE_LIMIT_NM, None
    assert np.array_equal(orbit.z_next, unlimited.z_next) and 15 < _peak_torque(w, None, 1) < 40
    tight = ExecConfig(rtol=1e-11, atol=1e-12, max_torque_nm=20.0)
    a = WalkerSpec(LIB.robot, tight, samples=0).build().stride_from(g, st)
    b = WalkerSpec(LIB.robot, tight, samples=0, backend="pinocchio").build().stride_from(g, st)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-8 and np.max(np.abs(a.z_next - orbit.z_next)) > 1e-6
    peaks = [float(np.max(np.abs(r.u))) for _, r in a.records]
    assert max(peaks) <= 20.0 * (1 + 1e-12) and max(peaks) > 20.0 * (1 - 1e-9)


@pytest.mark.parametrize("p", [0, 2])
def test_the_forecast_on_the_orbit_is_the_gaits_least_theta_dot(p):
    """``ModelWalker.forecast`` from the orbit's post-impact state: the least theta' of a step and
    the next, which on the orbit is the least theta' of the stride the walker walks (R1's is about
    0.38 rad/s, at mid-stance), and it never falls; a state that rolls back falls (None) before its
    touchdown would come."""
    from driftless.model.chain import THETA_GRAD
    from driftless.model.impact import impact
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=0).build()
    g = LIB.gaits[p]
    st = w.reset(g, LIB.fixed_points[p])
    walked = w.stride_from(g, st)
    least = min(float(np.min(r.qd @ THETA_GRAD)) for _, r in walked.records)
    imp = impact(w.plant, st.q, st.qd)
    step = w.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    f = w.forecast(step, imp.q, imp.qd)
    assert f.least == pytest.approx(least, abs=1e-6) and f.lands and f.lasted_s == np.inf
    assert 0.2 < least < 0.6
    slow = imp.qd * 0.5  # half the speed: it cannot climb over the stance toe
    f = w.forecast(w.law.begin_step(g, g, imp.q, slow, 1.0), imp.q, slow)
    assert f.least is None and not f.lands and 0 < f.lasted_s < walked.duration / 2
