"""A step back on our model's walker (``[recovery] step_back``): R1 of the shipped library pushed
backward by 3 N s at its step's start, above its bound, falls without it and with it puts the
swing foot down behind the stance toe, stands on both feet and re-steps onto its orbit, every
ground force within the friction cone and the plate; an unpushed walk is the same with it on."""

import numpy as np
import pytest

from driftless.control.reaction import RecoveryConfig
from driftless.errors import GaitFailure
from driftless.experiments.push import gait_bound
from driftless.gaits import load_library
from driftless.walk import ExecConfig, Push, WalkerSpec
from tests.step_backs import pushed_walk

LIB = load_library()
PUSH = Push(0, 0.0, (-3.0, 0.0))  # 3 N s backward at the first step's start
ON = WalkerSpec(LIB.robot, ExecConfig(), samples=0, recovery=RecoveryConfig(step_back=True))
OFF = WalkerSpec(LIB.robot, ExecConfig(), samples=0)


@pytest.mark.parametrize("spec", [OFF, WalkerSpec(LIB.robot, ExecConfig(), samples=0,
                                                  recovery=RecoveryConfig(enabled=False))],
                         ids=["reaction_on", "recovery_off"])
def test_the_push_is_above_the_bound_and_falls_without_the_step_back(spec):
    g, z = LIB.gaits[0], LIB.fixed_points[0]
    assert gait_bound(OFF, g, z).at(0.0, 180.0) < 3.0
    with pytest.raises(GaitFailure):
        pushed_walk(spec, PUSH)


@pytest.fixture(scope="module")
def stepped_back():
    w, outs = pushed_walk(ON, PUSH)
    return w, outs, np.asarray(LIB.fixed_points[0], float)


def test_with_the_step_back_the_walk_goes_back_onto_its_orbit(stepped_back):
    w, outs, z = stepped_back
    errors = [float(np.linalg.norm(o.z_next - z)) for o in outs]
    assert errors[0] < 1e-2 and errors[-1] < 1e-4, errors


def test_the_swing_foot_lands_behind_the_stance_toe_and_every_force_is_within_the_foot(stepped_back):
    w, outs, _ = stepped_back
    # the catch's record ends at the release, the swing toe on the ground (a phase that ends at
    # theta_c has it in the air)
    catches = [r for _, r in outs[0].records if not r.touchdown and abs(w.plant.swing_toe(r.q_end)[2]) < 1e-3]
    assert len(catches) == 1
    c = catches[0]
    assert w.plant.swing_toe(c.q_end)[0] < -0.1  # behind the stance toe
    assert np.max(np.abs(c.y)) < 0.05  # the plan is tracked
    for _, r in outs[0].records:
        F = r.grf
        assert np.all(F[:, 2] > 0) and np.all(np.hypot(F[:, 0], F[:, 1]) <= 0.7 * F[:, 2])
        assert np.all(np.abs(r.u[:, 0]) <= 0.06 * F[:, 2] + 1e-9) and np.max(np.abs(r.u)) <= 150.0


def test_an_unpushed_walk_is_the_same_with_the_step_back_on():
    g, z = LIB.gaits[1], LIB.fixed_points[1]
    a, b = ON.build(), OFF.build()
    za, zb = a.stride_from(g, a.reset(g, z)).z_next, b.stride_from(g, b.reset(g, z)).z_next
    assert np.array_equal(za, zb)


def test_a_push_an_eighth_into_the_step_is_caught_too():
    """There the swing toe is off the ground already; the catch lands it (within ``catch_tol_m``)."""
    g, z = LIB.gaits[0], LIB.fixed_points[0]
    late = Push(0, 0.125, (-3.0, 0.0))
    off = OFF.build()
    off.reset(g, z)
    with pytest.raises(GaitFailure):
        for k in range(3):
            off.stride(g, late if k == 0 else None)
    w = ON.build()
    w.reset(g, z)
    outs = [w.stride(g, late if k == 0 else None) for k in range(2)]
    assert float(np.linalg.norm(outs[-1].z_next - np.asarray(z, float))) < 1e-3


def test_the_walker_steps_back_where_the_model_predicts_a_fall_or_a_near_stall():
    """``step_back_reason``: a predicted fall always; a step predicted to pass with theta' below
    ``step_back_below_rad_s`` only with that threshold and before mid-stance; nothing with the
    step back off."""
    from driftless.walk.model_walker import StepPrediction
    from driftless.walk.step_back import NEAR_STALL, step_back_reason

    slow = StepPrediction(np.zeros(9), np.zeros(9), 1.0, None, 0.15, 0.0)
    laws = {below: WalkerSpec(LIB.robot, ExecConfig(), samples=0, recovery=RecoveryConfig(
        step_back=True, step_back_below_rad_s=below)).build().law for below in (0.0, 0.2)}
    early, late = np.zeros(9), np.zeros(9)
    early[1], late[1] = 0.1, -0.1  # theta = -q2 - q4 / 2: -0.1 before mid-stance, 0.1 after it
    assert step_back_reason(laws[0.0], lambda *a: None, None, early, early) == "fall"
    assert step_back_reason(laws[0.0], lambda *a: None, None, late, late) == "fall"
    assert step_back_reason(laws[0.0], lambda *a: slow, None, early, early) is None
    assert step_back_reason(laws[0.2], lambda *a: slow, None, early, early) == NEAR_STALL
    assert step_back_reason(laws[0.2], lambda *a: slow, None, late, late) is None
    assert step_back_reason(laws[0.2], lambda *a: slow._replace(least_thetadot=0.25), None, early, early) is None
    assert step_back_reason(OFF.build().law, lambda *a: None, None, early, early) is None


def test_a_catch_aimed_below_the_plan_pulls_the_swing_toe_down():
    """``tracking_torques`` with ``toe_drop_m`` (MuJoCo's plate that hovers once the catch is due):
    the toe's acceleration under the torques points further down than on the plan's own path."""
    from driftless.control.contact_qp import ContactTerms
    from driftless.control.step_back import StepBackConfig
    from driftless.walk.step_back import tracking_torques

    w = OFF.build()
    g, z = LIB.gaits[0], LIB.fixed_points[0]
    st = w.reset(g, z)
    q, qd = st.q, np.zeros(9)  # at rest on the pre-impact posture, the swing toe on the ground

    class AtRest:  # a plan that holds the posture: (phase, q, q', q'', u, lambda)
        def reference(self, t):
            return 0, q, qd, np.zeros(9), np.zeros(7), np.zeros(3)

    here = ContactTerms.at(w.plant, q, qd)
    down = []
    for drop in (0.0, 0.01):
        u, _ = tracking_torques(w.plant, here, AtRest(), 0.0, q, qd, None, 0.06, 150.0, StepBackConfig(), 0.0, drop)
        qdd, _ = here.accelerations(u, None)
        down.append(float((here.J @ qdd + here.Jdqd)[2]))
    assert down[1] < down[0] - 1.0, down  # m/s^2: 400 (1/s^2) x 0.01 m and 40 (1/s) x 0.05 m/s


def test_a_near_stalls_step_back_without_a_plan_leaves_the_step_as_it_was(monkeypatch):
    """Where the model predicts the step to pass (a near stall), a plan IPOPT does not find
    leaves the walker on its step; where it predicts a fall, the failure is the walk's."""
    w = ON.build()
    g, z = LIB.gaits[0], LIB.fixed_points[0]
    st = w.reset(g, z)

    def no_plan(*args):
        raise GaitFailure("step_back", "IPOPT: Restoration_Failed")
    monkeypatch.setattr(w, "step_back_plan", no_plan)
    step = w.law.begin_step(g, g, st.q, st.qd, 1.0)
    assert w._step_back((step, st.q, st.qd), step, st.q, st.qd, None, 0.0, [], True) is None
    with pytest.raises(GaitFailure, match="Restoration_Failed"):
        w._step_back((step, st.q, st.qd), step, st.q, st.qd, None, 0.0, [], False)


def test_a_near_stalls_re_step_is_planned_to_keep_the_preferred_margin_then_its_own(monkeypatch):
    """A step back after a predicted fall plans its re-step at the step back's own least theta'
    (0.2 rad/s) and takes that plan; after a near stall first at ``[recovery]
    prefer_thetadot_rad_s`` (0.3), and where that plan's double support is the longest allowed or
    its re-step falls on the controller's model, at its own, whose re-step must stand too."""
    import types

    from driftless.control.step_back import StepBackConfig
    from driftless.walk import model_walker
    from driftless.walk.step_back import restep_floors, stretched

    own = StepBackConfig()
    assert restep_floors(own, RecoveryConfig(), False) == (own,)
    assert [c.min_thetadot for c in restep_floors(own, RecoveryConfig(), True)] == [0.3, 0.2]
    assert restep_floors(own, RecoveryConfig(prefer_thetadot_rad_s=0.2), True) == (own,)
    low = RecoveryConfig(min_thetadot_rad_s=0.05, prefer_thetadot_rad_s=0.1)
    assert restep_floors(own, low, True) == (own,)
    longest = own.durations[1][1]
    assert stretched(types.SimpleNamespace(durations=(0.3, longest, 1.0)), own)
    assert not stretched(types.SimpleNamespace(durations=(0.3, longest - 0.01, 1.0)), own)

    # the walker's planner hands the floors to the optimisation in turn
    seen, plans, stands = [], [], []

    def fake_plan(*args):
        seen.append(args[-1].min_thetadot)
        return types.SimpleNamespace(durations=(0.3, plans.pop(0), 1.0))
    monkeypatch.setattr(model_walker, "plan_step_back", fake_plan)
    monkeypatch.setattr(model_walker, "restep_stands", lambda *args: stands.pop(0))
    w = ON.build()
    g, z = LIB.gaits[0], LIB.fixed_points[0]
    st = w.reset(g, z)
    step = w.law.begin_step(g, g, st.q, st.qd, 1.0)
    start = (step, st.q, st.qd)

    def planned(near_stall, double_supports, standing):
        seen.clear(), plans.extend(double_supports), stands.extend(standing)
        return w.step_back_plan(start, st.q, st.qd, near_stall).durations[1]
    assert planned(False, [longest], []) == longest and seen == [0.2]  # a fall's plan: taken as it is
    assert planned(True, [0.1], [True]) == 0.1 and seen == [0.3]
    assert planned(True, [0.1, 0.2], [False, True]) == 0.2 and seen == [0.3, 0.2]
    assert planned(True, [longest, longest], [True]) == longest and seen == [0.3, 0.2]
    with pytest.raises(GaitFailure, match="falls on the controller's model"):
        planned(True, [0.1, 0.2], [False, False])
    assert not plans and not stands
