"""The reaction within a step (``control.reaction``): a push detected from the measured state
re-targets the rest of the step; an unpushed walk is never touched; a pushed walk that falls
without it walks on with it, on our model and in MuJoCo."""

import dataclasses

import numpy as np
import pytest

from driftless.control.gait import configuration
from driftless.control.hzd import StepOutputs, theta_of
from driftless.control.law import StepLaw
from driftless.control.reaction import Reaction, RecoveryConfig
from driftless.errors import GaitFailure
from driftless.gaits import load_library
from driftless.model.chain import THETA_GRAD
from driftless.model.impact import impact
from driftless.walk import ExecConfig, WalkerSpec
from driftless.walk.push import Push

LIB = load_library()
SPEC = WalkerSpec(LIB.robot, ExecConfig(), samples=0)
OFF = dataclasses.replace(SPEC, recovery=RecoveryConfig(enabled=False))


def _mid_step(p: int, frac: float):
    """A step's outputs (R2 carries h_s) and a state of its orbit at ``frac`` of the step."""
    w = SPEC.build()
    g = LIB.gaits[p]
    st = w.reset(g, LIB.fixed_points[p])
    imp = impact(w.plant, st.q, st.qd)
    out = StepOutputs.after_impact(g, w.law.surface(g), imp.q, imp.qd, 1.0)
    stride = w.stride_from(g, st)
    q, qd = np.vstack([r.q for _, r in stride.records[:2]]), np.vstack([r.qd for _, r in stride.records[:2]])
    th = q @ THETA_GRAD
    i = int(np.argmin(np.abs(th - (out.theta_plus + frac * (out.theta_minus - out.theta_plus)))))
    return out, q[i], qd[i]


@pytest.mark.parametrize("p", [0, 1])
def test_the_retargeted_step_starts_matched_and_ends_on_the_steps_own_path(p):
    """At the measured state y = y' = 0; past the new theta_c the path is the step's own h_d + h_s
    (h_c of the impact long gone), to rounding: the step still ends on S cap Z."""
    out, q, qd = _mid_step(p, 0.6)
    kick = qd.copy()
    kick[4:] += np.array([0.3, -0.2, 0.4, 0.1, -0.3])
    new = out.retargeted(q, kick, 0.5)
    y, yd = new.output(q, kick)
    assert np.max(np.abs(y)) < 1e-12 and np.max(np.abs(yd)) < 1e-12
    assert new.theta_c == pytest.approx(theta_of(q) + 0.5 * (out.theta_minus - theta_of(q)))
    for th in np.linspace(new.theta_c + 1e-9, out.theta_minus, 6):
        for a, b in zip(new.path(th), out.path(th)):
            assert np.allclose(a, b, atol=1e-12)


def test_only_a_jump_above_the_threshold_is_a_push():
    out, q, qd = _mid_step(0, 0.3)
    whole = (out.theta_plus, out.theta_minus)
    r = Reaction(RecoveryConfig(detect_rad_s=0.05))
    assert r.react(out, q, qd, qd, whole) is None
    small = qd.copy()
    small[8] += 0.04
    assert r.react(out, q, qd, small, whole) is None
    big = qd.copy()
    big[8] += 0.2
    assert r.react(out, q, qd, big, whole) is not None
    back = big.copy()
    back[1] += 5.0  # theta' = -q2' - q4'/2 < 0: a walk rolling back is not re-targeted
    assert r.react(out, q, qd, back, whole) is None
    late, ql, qdl = _mid_step(0, 0.95)  # less than min_rest (0.1) of the step left: the PD's
    kick = qdl.copy()
    kick[8] += 0.2
    assert r.react(late, ql, qdl, kick, whole) is None
    assert Reaction(RecoveryConfig(min_rest=0.0)).react(late, ql, qdl, kick, whole) is not None
    # a second push in a step re-targeted at 0.9 of it: min_rest is of the whole step, not of the rest
    again, qa, qda = _mid_step(0, 0.9)
    retargeted = again.retargeted(qa, qda, 0.5)
    assert r.react(retargeted, ql, qdl, kick, whole) is None


def test_the_unpushed_walk_is_the_same_bits_with_the_reaction_on():
    g, z = LIB.gaits[1], LIB.fixed_points[1]
    a, b = SPEC.build(), OFF.build()
    sa, sb = a.reset(g, z), b.reset(g, z)
    for _ in range(2):
        oa, ob = a.stride_from(g, sa), b.stride_from(g, sb)
        assert np.array_equal(oa.z_next, ob.z_next) and np.array_equal(oa.com_end, ob.com_end)
        sa, sb = oa.state, ob.state


def _strides(spec, push: Push, strides: int = 4, primitive: int = 0):
    """The outcomes of a walk from z* pushed in its first stride: a generator (a fall raises)."""
    w = spec.build()
    g = LIB.gaits[primitive]
    w.reset(g, LIB.fixed_points[primitive])
    for k in range(strides):
        yield w.stride(g, push if k == 0 else None)


def _walks(spec, push: Push, strides: int = 4, primitive: int = 0) -> str:
    try:
        for _ in _strides(spec, push, strides, primitive):
            pass
    except GaitFailure as exc:
        return exc.kind
    return ""


BACK_LATE = Push(0, 0.75, (-2.0, 0.0))  # 2 N s backward at 3/4 of the step (below its bound, 2.98 N s)


def test_a_late_backward_push_that_fells_the_robot_is_walked_off_with_the_reaction():
    assert _walks(OFF, BACK_LATE) == "friction"
    assert _walks(SPEC, BACK_LATE) == ""


@pytest.mark.parametrize("engine", ["model", "mujoco"])
def test_a_pushed_walk_keeps_both_knees_bent_the_way_a_knee_bends(engine):
    """Neither our model nor the MJCF limits the knees, so a recovery could lean on a knee bent
    backwards. R1 pushed forward by 2 N s at the step's start is the 8 x 8's walk (2 N s) with the
    least knee bend (0.014 rad on our model, 0.016 in MuJoCo; the orbit keeps 0.030): at every
    sample of its pushed stride and the three after, the stance knee q4 > 0 and the swing knee q9 <
    0 (docs/push_recovery.md)."""
    walk = _strides(dataclasses.replace(SPEC, engine=engine, samples=50), Push(0, 0.0, (2.0, 0.0)))
    q = np.vstack([r.q for out in walk for _, r in out.records])
    assert q[:, 3].min() > 0.005 and q[:, 8].max() < -0.005


def test_the_reaction_works_in_mujoco_too():
    mj = dataclasses.replace(SPEC, engine="mujoco")
    assert _walks(dataclasses.replace(mj, recovery=RecoveryConfig(enabled=False)), BACK_LATE) != ""
    assert _walks(mj, BACK_LATE) == ""


def test_the_reacting_walk_is_the_same_on_the_compiled_loop_and_the_pinocchio_reference():
    tight = ExecConfig(rtol=1e-11, atol=1e-12)
    st = SPEC.build().reset(LIB.gaits[0], LIB.fixed_points[0])
    a = dataclasses.replace(SPEC, loop=tight).build().stride_from(LIB.gaits[0], st, BACK_LATE)
    b = dataclasses.replace(SPEC, loop=tight, backend="pinocchio").build().stride_from(LIB.gaits[0], st, BACK_LATE)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-8
    with pytest.raises(GaitFailure, match="friction"):  # the reaction acted: without it this stride slips
        dataclasses.replace(OFF, loop=tight).build().stride_from(LIB.gaits[0], st, BACK_LATE)


BACK_EARLY = Push(0, 0.0, (-1.5, 0.0))  # 1.5 N s backward at the step's start: above R1's bound (1.25 N s)


def test_the_reaction_offers_one_path_per_h_c_length_in_order():
    out, q, qd = _mid_step(0, 0.3)
    kick = qd.copy()
    kick[8] += 0.2
    paths = Reaction(RecoveryConfig(corr_frac=0.5, alternatives=(0.7, 0.9))).react(out, q, qd, kick,
                                                                                  (out.theta_plus, out.theta_minus))
    th = theta_of(q)
    assert [p.theta_c for p in paths] == pytest.approx([th + c * (out.theta_minus - th) for c in (0.5, 0.7, 0.9)])


@pytest.mark.parametrize("engine", ["model", "mujoco"])
def test_the_model_picks_a_longer_h_c_where_the_default_falls(engine, monkeypatch, returns_of):
    """Above the library's bound at the step's start, h_c over half the rest of the step rolls the
    robot back; the controller's prediction picks a longer one that carries it over mid-stance
    (the constraints are re-targeted, so the library's bound does not hold them), on both
    engines. Without alternatives the same push falls."""
    base = dataclasses.replace(SPEC, engine=engine)
    chosen = returns_of(Reaction, "react")
    assert _walks(base, BACK_EARLY) == ""
    assert chosen and len(chosen[0]) == 1 + len(base.recovery.alternatives)
    monkeypatch.undo()
    alone = dataclasses.replace(base, recovery=RecoveryConfig(alternatives=(), landing_dx_m=(), landing_dy_m=()))
    assert _walks(alone, BACK_EARLY) in ("clearance", "liftoff")


BACK_LATE_3 = Push(0, 0.875, (-3.0, 0.0))  # 3 N s backward at 7/8 of the step: the next step rolls back


def test_the_impacts_after_a_push_are_steadied_by_the_model():
    """After a hard late push the pushed step ends well, but the next step, with the gait's own
    h_c from that impact, rolls back over its stance toe (the swing toe lands behind); predicted so
    on the controller's model, the step is re-targeted from the post-impact state with a path that
    stands ([recovery] impact_steps), and the walk goes on. With impact_steps = 0 the same push
    falls, in the step after the pushed one."""
    assert _walks(SPEC, BACK_LATE_3) == ""
    none = dataclasses.replace(SPEC, recovery=RecoveryConfig(impact_steps=0))
    with pytest.raises(GaitFailure, match="clearance") as fell:
        w = none.build()
        w.reset(LIB.gaits[0], LIB.fixed_points[0])
        w.stride(LIB.gaits[0], BACK_LATE_3)
    assert fell.value.step == 1


def test_the_landing_shifts_are_tried_nearest_first_without_the_null_shift():
    r = Reaction(RecoveryConfig(landing_dx_m=(0.1, 0.0, -0.05), landing_dy_m=(0.0, 0.05)))
    assert r.shifts == [(0.0, 0.05), (-0.05, 0.0), (-0.05, 0.05), (0.1, 0.0), (0.1, 0.05)]
    assert Reaction(RecoveryConfig(landing_dx_m=(), landing_dy_m=(0.05,))).shifts == []
    assert Reaction(RecoveryConfig(landing_dx_m=(0.0,), landing_dy_m=(0.0,))).shifts == []


BACK_START_2 = Push(0, 0.0, (-2.0, 0.0))  # 2 N s backward at the step's start: 1.6 times R1's bound


def test_where_no_h_c_length_stands_the_model_moves_the_landing(returns_of):
    """2 N s backward at the step's start: every h_c length rolls R1 back, and the controller's
    prediction finds a landing that stands, one of the shifts (a shorter step, which touches down
    earlier in theta); the swing toe comes down there, and the walk goes on. Without shifts the same
    push falls."""
    chosen = returns_of(StepLaw, "react")
    w = SPEC.build()
    g = LIB.gaits[0]
    w.reset(g, LIB.fixed_points[0])
    first = w.stride(g, BACK_START_2)
    for _ in range(3):
        w.stride(g)
    law = chosen[0]
    m = w.law.model
    own = m.swing_toe(configuration(law.surface.theta_minus, law.gait.alpha[:, -1]))
    asked = m.swing_toe(configuration(law.outputs.theta_minus, law.outputs.gait.alpha[:, -1]))
    shift = tuple(np.round(asked[:2] - own[:2], 9))
    assert shift in w.law.reaction.shifts
    assert law.outputs.theta_minus < law.surface.theta_minus and shift[0] < 0  # shorter, earlier
    r = first.records[1][1]  # the pushed step's second phase ends at its touchdown
    assert r.touchdown
    c, sn = np.cos(r.q_end[0]), np.sin(r.q_end[0])  # in the stance foot's frame (its yaw q1 turned back)
    toe = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]]) @ m.swing_toe(r.q_end)
    assert np.max(np.abs(toe - asked)) < 1e-6  # the toe lands where it was asked (tracking to y = 0)
    none = dataclasses.replace(SPEC, recovery=RecoveryConfig(landing_dx_m=(), landing_dy_m=()))
    assert _walks(none, BACK_START_2) == "clearance"


BACK_MID_5 = Push(0, 0.5, (-5.1, 0.0))  # 5.1 N s backward at R1's mid-stance (its bound there: 6.5)


def test_where_every_retargeted_path_falls_the_pick_keeps_the_steps_own_law(monkeypatch):
    """5.1 N s backward at R1's mid-stance: every re-targeted path (each h_c length, each landing)
    is predicted to fall within the step, and the step's own law, its PD terms chasing the jump, to
    stand; with a forecast three steps long, and four (the default), the pick takes it and the walk
    goes on. Forced to take the first re-targeted path, the same push falls. (Before the motors'
    limit, ``[execute] max_torque_nm``, the own law's PD chase was predicted to fall in the fourth
    step on torques beyond the motors, and with four steps the pick took the first path that
    lands.)"""
    import driftless.control.law as law_module
    taken = []
    real = StepLaw.react
    three = dataclasses.replace(SPEC, recovery=RecoveryConfig(forecast_steps=3))

    def react(self, *args):
        out = real(self, *args)
        taken.append(out is self)
        return out
    monkeypatch.setattr(StepLaw, "react", react)
    assert _walks(three, BACK_MID_5) == "" and taken == [True]
    assert _walks(SPEC, BACK_MID_5) == "" and taken == [True, True]
    monkeypatch.setattr(law_module, "_pick", lambda laws, *a: next(iter(laws)))
    assert _walks(three, BACK_MID_5) != "" and _walks(SPEC, BACK_MID_5) != ""


def test_the_forecast_takes_the_next_step_as_the_impact_steadying_would(monkeypatch):
    """R1 pushed back by 3 N s at 7/8 of the step: on the path the reaction takes, the next step
    with the gait's own h_c rolls back, and one of its longer h_c lengths stands; the forecast
    counts the walk as standing (what the walker's steadying at that impact does), and without
    those lengths as landing and then falling."""
    seen = []
    real = StepLaw.react

    def react(self, q, qd_before, qd_after, forecast=None):
        out = real(self, q, qd_before, qd_after, forecast)
        seen.append((out, q.copy(), qd_after.copy()))
        return out
    monkeypatch.setattr(StepLaw, "react", react)
    assert _walks(SPEC, BACK_LATE_3) == ""
    law, q, qd = seen[0]
    w = SPEC.build()
    f = w._prediction().forecast(law, q, qd)
    assert f.least is not None and f.lands
    monkeypatch.setattr(StepLaw, "lengthened", lambda self, q, qd: iter(()))
    f = w._prediction().forecast(law, q, qd)
    assert f.least is None and f.lands and np.isfinite(f.lasted_s)


FORWARD_MID_6 = Push(0, 0.5, (6.0, 0.0))  # 6 N s forward at R1's mid-stance


def test_a_forecast_three_steps_long_avoids_the_steadied_path_that_leads_nowhere():
    """6 N s forward at R1's mid-stance: at the first impact the gait's own step is predicted to
    fall and a longer h_c length to stand for two steps, but from its end no path stands, and the
    walk slips two impacts later. Forecasting three steps ([recovery] forecast_steps) the pick
    passes that path over for one that leads on, and the walk goes on (and so with four, the
    default). Measured without the tracking bound (``max_tracking_error_rad``): with it, two steps
    pass that path over too, its outputs leaving their path on the model."""
    three = dataclasses.replace(SPEC, recovery=RecoveryConfig(forecast_steps=3))
    assert _walks(three, FORWARD_MID_6) == "" and _walks(SPEC, FORWARD_MID_6) == ""
    two = dataclasses.replace(SPEC, recovery=RecoveryConfig(forecast_steps=2, max_tracking_error_rad=10.0))
    assert _walks(two, FORWARD_MID_6) != ""
    assert _walks(dataclasses.replace(SPEC, recovery=RecoveryConfig(forecast_steps=2)), FORWARD_MID_6) == ""


FORWARD_LATE_R2 = Push(0, 0.875, (4.2, 0.0))  # 4.2 N s forward at 7/8 of R2's step


def test_a_forecast_four_steps_long_walks_on_after_a_late_forward_push():
    """4.2 N s forward at 7/8 of R2's step walks on with the defaults (four forecast steps) and with
    four steps on the least stall margin alone and no tracking bound. (Before the motors' limit,
    ``[execute] max_torque_nm``, the same push with three steps took a path that fell in the fourth
    and slipped; with the motors held within 150 N m three steps walk on too, and no push forward at
    7/8 of R1's or R2's step from 3.6 to 8.0 N s, nor of R3's from 5.0 to 7.5, parts three steps
    from four: docs/push_recovery.md.)"""
    assert RecoveryConfig().forecast_steps == 4
    assert _walks(SPEC, FORWARD_LATE_R2, primitive=1) == ""
    least = RecoveryConfig().min_thetadot_rad_s
    four = dataclasses.replace(SPEC, recovery=RecoveryConfig(forecast_steps=4, prefer_thetadot_rad_s=least,
                                                             max_tracking_error_rad=10.0))
    assert _walks(four, FORWARD_LATE_R2, primitive=1) == ""


BACK_START_1 = Push(0, 0.0, (-1.0, 0.0))  # 1 N s backward at the step's start
BACK_START_18 = Push(0, 0.0, (-1.8, 0.0))  # 1.8 N s backward at the step's start


def test_in_mujoco_a_push_in_the_touchdowns_bounce_is_reacted_to_after_it():
    """MuJoCo's stance plate bounces after a touchdown (tests/walk/test_mujoco_walker.py), and a
    state measured in the bounce is not one the controller's model, pinned at its toe, predicts
    from. R1 pushed back by 1.8 N s at the step's start: reacting at once, the walk slips (and lifts
    off its stance plate without the load gate, ``push_load_gate_n``, which then acts in the
    bounce); reacting at ``[mujoco] react_after_s`` (0.08 s) it walks on. With the least stall
    margin alone (``prefer_thetadot_rad_s`` 0.2) even 1 N s falls reacting at once: the pick takes
    a path predicted to stand that slows to a crawl and slips a step later."""
    mj = dataclasses.replace(SPEC, engine="mujoco")
    assert mj.mujoco.react_after_s == 0.08
    at_once = dataclasses.replace(mj, mujoco=dataclasses.replace(mj.mujoco, react_after_s=0.0))
    assert _walks(mj, BACK_START_18) == "" and _walks(at_once, BACK_START_18) == "slip"
    ungated = dataclasses.replace(at_once.mujoco, push_load_gate_n=0.0)
    assert _walks(dataclasses.replace(at_once, mujoco=ungated), BACK_START_18) == "liftoff"
    least = dataclasses.replace(mj.recovery, prefer_thetadot_rad_s=mj.recovery.min_thetadot_rad_s)
    assert _walks(dataclasses.replace(mj, recovery=least), BACK_START_1) == ""
    assert _walks(dataclasses.replace(at_once, recovery=least), BACK_START_1) == "slip"


FORWARD_LEFT_LATE = Push(0, 0.875, (2.0 * np.cos(np.pi / 4), 2.0 * np.sin(np.pi / 4)))  # 2 N s at 45 deg, 7/8


def test_in_mujoco_the_reaction_torques_are_scaled_by_the_load_of_a_plate_the_push_unloaded():
    """R2 pushed forward-left (45 deg) by 2 N s at 7/8 of its step, in MuJoCo. The force unloads
    the stance plate (about 60 N against 264 N before it), which cannot pull as the model's pinned
    toe does; the reaction's torques, computed for a toe the ground holds, then spin the stance
    leg and the plate slips within 25 ms. Scaled by the plate's load below ``[mujoco]
    push_load_gate_n`` (100 N) until the touchdown, the walk goes on. Unpushed, the gate changes
    nothing (it acts only after a reaction)."""
    mj = dataclasses.replace(SPEC, engine="mujoco")
    assert mj.mujoco.push_load_gate_n == 100.0
    ungated = dataclasses.replace(mj, mujoco=dataclasses.replace(mj.mujoco, push_load_gate_n=0.0))
    assert _walks(mj, FORWARD_LEFT_LATE, primitive=1) == ""
    assert _walks(ungated, FORWARD_LEFT_LATE, primitive=1) == "slip"
    g, z = LIB.gaits[1], LIB.fixed_points[1]
    ends = []
    for spec in (mj, ungated):
        w = spec.build()
        w.reset(g, z)
        ends.append(np.concatenate([w.stride(g).z_next for _ in range(2)]))
    assert np.array_equal(ends[0], ends[1])


FORWARD_LATE_R3 = Push(0, 0.75, (2.0, 0.0))  # 2 N s forward at 3/4 of R3's step


def test_in_mujoco_the_pick_takes_a_path_the_model_holds_over_one_it_does_not():
    """R3 pushed forward by 2 N s at 3/4 of its step, in MuJoCo. Every re-targeted path that the
    controller's model predicts to keep the stall margin leaves its outputs 0.19 rad or more from
    the path there (the ankle-roll torque on the foot's limit), and the first of them, taken
    without the tracking bound, slips a step later. The step's own law, its PD terms chasing the
    jump, keeps 0.41 rad/s with its outputs within 0.05 rad: with ``[recovery]
    max_tracking_error_rad`` (0.12 rad) the pick takes it, and the walk goes on."""
    mj = dataclasses.replace(SPEC, engine="mujoco")
    assert mj.recovery.max_tracking_error_rad == 0.12
    assert _walks(mj, FORWARD_LATE_R3, 5, primitive=2) == ""
    untracked = dataclasses.replace(mj, recovery=dataclasses.replace(mj.recovery, max_tracking_error_rad=10.0))
    assert _walks(untracked, FORWARD_LATE_R3, 5, primitive=2) == "slip"
