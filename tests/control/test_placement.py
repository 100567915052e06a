"""Foot placement (``control.placement``): the H-LIP law is deadbeat on the pendulum it is
derived from, the landing posture puts the toe where it is asked, the re-targeted path ends there,
and the law changes nothing without a deviation and keeps its limits. (The walkers' use of it:
tests/walk/test_course.py.)"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm

from driftless.control.gait import configuration
from driftless.control.hzd import StepOutputs, theta_of
from driftless.control.placement import Placement, hlip_step, landing_posture, shifted_landings
from driftless.errors import GaitFailure
from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.model.chain import THETA_GRAD
from driftless.walk import ExecConfig, WalkerSpec

LIB = load_library()
OFF = WalkerSpec(LIB.robot, ExecConfig(), samples=0)


def test_the_hlip_change_is_deadbeat_on_the_linear_pendulum():
    """X_{k+1} = e^{A T} (X_k - (u_k, 0)) per axis: the law brings any deviation to zero in two
    steps (A + B K nilpotent)."""
    z0, T, g = 0.66, 0.9, 9.81
    lam = math.sqrt(g / z0)
    step = expm(np.array([[0.0, 1.0], [lam**2, 0.0]]) * T)
    rng = np.random.default_rng(0)
    for _ in range(5):
        e = rng.normal(size=(2, 2)) * [[0.05, 0.05], [0.2, 0.2]]  # rows (p, v), columns (x, y)
        for _ in range(2):
            du = hlip_step(e[0], e[1], z0, T, g)
            e = step @ (e - np.vstack([du, np.zeros(2)]))
        assert np.max(np.abs(e)) < 1e-12
    with pytest.raises(ValueError, match="positive"):
        hlip_step(np.zeros(2), np.zeros(2), -0.1, T)


def _model_and_end(p: int = 0):
    w = OFF.build()
    g = LIB.gaits[p]
    return w.law.model, w.law.surface(g), g.alpha[:, -1]


def test_the_landing_posture_puts_the_toe_on_the_point_and_keeps_the_library_landing():
    model, surf, end = _model_and_end()
    same = landing_posture(model, end, surf.theta_minus, surf.swing_toe[:2])
    assert same.theta == pytest.approx(surf.theta_minus, abs=1e-6)
    assert np.allclose(same.qa, end, atol=1e-6)
    for shift, later in (((0.06, 0.03), True), ((-0.08, -0.02), False)):
        target = surf.swing_toe[:2] + shift
        land = landing_posture(model, end, surf.theta_minus, target)
        toe = model.swing_toe(configuration(land.theta, land.qa))
        assert np.max(np.abs(toe - [*target, 0.0])) < 1e-9
        assert (land.theta > surf.theta_minus) == later  # a longer step touches down later in theta
        unchanged = [0, 1, 2, 3, 6]  # the stance outputs and the swing knee keep the library's end
        assert np.array_equal(land.qa[unchanged], end[unchanged])


def test_a_point_out_of_the_legs_reach_is_a_named_failure():
    model, surf, end = _model_and_end()
    with pytest.raises(GaitFailure, match="out of the leg's reach") as err:
        landing_posture(model, end, surf.theta_minus, np.array([1.5, -0.3]))
    assert err.value.kind == "placement"


def _mid_step(frac: float):
    w = OFF.build()
    g = LIB.gaits[1]
    st = w.reset(g, LIB.fixed_points[1])
    imp = impact(w.plant, st.q, st.qd)
    out = StepOutputs.after_impact(g, w.law.surface(g), imp.q, imp.qd, 1.0)
    r = w.stride_from(g, st).records[1][1]
    i = int(np.argmin(np.abs(r.q @ THETA_GRAD - (out.theta_plus + frac * (out.theta_minus - out.theta_plus)))))
    return w, out, r.q[i], r.qd[i]


def test_the_shifted_landings_put_the_toe_at_each_shift_in_order_and_leave_out_what_cannot_be():
    """Each landing's toe is the path's own landing moved by its shift, in the order asked; a
    shift out of the leg's reach (1 m) and one landing before ``earliest`` are left out."""
    model, surf, end = _model_and_end()
    base = surf.swing_toe[:2]
    shifts = [(0.05, 0.0), (1.0, 0.0), (-0.1, 0.05), (0.0, -0.05)]
    lands = list(shifted_landings(model, end, surf.theta_minus, shifts, surf.theta_plus))
    assert len(lands) == 3
    for land, du in zip(lands, [shifts[0], shifts[2], shifts[3]]):
        toe = model.swing_toe(configuration(land.theta, land.qa))
        assert np.max(np.abs(toe - [*(base + du), 0.0])) < 1e-9
    # a shorter step lands earlier in theta: with earliest between the two, only the longer stays
    short, long_ = lands[1].theta, lands[0].theta
    assert short < surf.theta_minus < long_
    kept = list(shifted_landings(model, end, surf.theta_minus, [shifts[2], shifts[0]], (short + long_) / 2))
    assert [k.theta for k in kept] == pytest.approx([long_])


def test_the_path_retargeted_to_a_landing_starts_matched_and_ends_on_the_landing():
    w, out, q, qd = _mid_step(0.6)
    surf = w.law.surface(LIB.gaits[1])
    land = landing_posture(w.law.model, out.gait.alpha[:, -1], out.theta_minus, surf.swing_toe[:2] + [0.05, 0.02])
    kick = qd.copy()
    kick[4:] += 0.1
    new = out.retargeted(q, kick, 0.5, land)
    y, yd = new.output(q, kick)
    assert np.max(np.abs(y)) < 1e-12 and np.max(np.abs(yd)) < 1e-12
    assert new.theta_minus == land.theta
    h, h1, _ = new.path(land.theta)
    assert np.allclose(h, land.qa, atol=1e-12)
    cut = out.retargeted(q, kick, 0.5)  # the same cut without the landing: the same end slope in s
    end_slope = [o.path(o.theta_minus)[1] * (o.theta_minus - o.theta_plus) for o in (new, cut)]
    assert np.allclose(*end_slope, atol=1e-12)
    with pytest.raises(ValueError, match="not ahead"):
        out.retargeted(q, kick, 0.5, dataclasses.replace(land, theta=theta_of(q) - 0.01))


def test_the_law_changes_nothing_without_a_deviation_and_keeps_its_limits():
    w, out, q, qd = _mid_step(0.3)
    model, surf = w.law.model, w.law.surface(LIB.gaits[1])
    pred = w.predict(w.law.begin_step(LIB.gaits[1], LIB.gaits[1], q, qd, 1.0), q, qd)
    law = Placement(max_shift_m=0.05, min_width_m=0.28, min_progress=0.5)
    args = (model, surf, out.theta_minus, out.gait.alpha[:, -1])
    assert law.landing(*args, pred, pred, theta_of(q)) is None  # zero deviation, zero change
    fast = (pred[0], pred[1] + np.linalg.pinv(model.frame_jacobian(pred[0], "pelvis")[:3, 3:]) @ [1.0, 1.0, 0.0],
            pred[2])  # the CoM much faster forward and to the left
    land = law.landing(*args, pred, fast, theta_of(q))
    shift = land.toe[:2] - model.swing_toe(configuration(out.theta_minus, out.gait.alpha[:, -1]))[:2]
    assert shift[0] == pytest.approx(0.05, abs=1e-6)  # clipped to max_shift_m
    assert abs(land.toe[1]) == pytest.approx(0.28, abs=1e-6)  # no nearer than min_width_m sideways
