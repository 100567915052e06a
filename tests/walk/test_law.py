"""The one control law (control.law): the compiled law equals the Python reference at any state,
h_c acts until theta_c, and the event law moves only the stride's gait."""

import numpy as np
import pytest

from driftless.control.event_feedback import design_event_feedback
from driftless.control.hzd import theta_of
from driftless.control.law import HZDLaw
from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.walk import initial_state


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def step(model, lib):
    law = HZDLaw(model, 100.0, 20.0)
    g = lib.gaits[1]
    st = initial_state(law.surface(g), model, lib.reports[1].z_star)
    imp = impact(model, st.q, st.qd)
    return law, law.begin_step(g, g, imp.q, imp.qd, 1.0), imp


def test_the_compiled_law_is_the_reference(model, step):
    """u of the compiled closed loop equals u of ``IOLinearizingController`` (Pinocchio's M, h) at
    random states, on both sides of theta_c."""
    law, s, imp = step
    rng = np.random.default_rng(0)
    ref = s.reference()
    checked = {1.0: 0, 0.0: 0}
    for _ in range(200):
        q = imp.q + rng.normal(0, 0.03, 9)
        q[1] -= rng.uniform(0.0, 0.4)  # theta = -q2 - q4/2 along the step
        qd = imp.qd + rng.normal(0, 0.2, 9)
        hc = s.hc_on(theta_of(q))
        if checked[hc] >= 5:
            continue
        M, h = model.mass_matrix(q), model.nonlinear_effects(q, qd)
        assert np.allclose(s.control(hc)(q, qd, M, h), ref(q, qd, M, h), rtol=1e-9, atol=1e-9)
        checked[hc] += 1
    assert checked == {1.0: 5, 0.0: 5}


def test_hc_acts_until_theta_c_and_the_outputs_vanish_after_the_impact(step):
    """h_c is matched to the post-impact state: y = 0 there; the evaluator switches h_c off at the
    first theta past theta_c, and evaluating u changes nothing of the law."""
    law, s, imp = step
    assert s.hc_on(s.theta_c - 1e-9) == 1.0 and s.hc_on(s.theta_c) == 0.0
    u, y = s.evaluator()(imp.q, imp.qd, theta_of(imp.q))
    assert np.max(np.abs(y)) < 1e-12 and np.all(np.isfinite(u))
    ev = s.evaluator()
    q_late = imp.q.copy()
    q_late[1] -= 0.5  # theta = -q2 - q4/2: far past theta_c
    _, y_on = s.evaluator()(q_late, imp.qd, s.theta_c - 1e-6)  # told it is before theta_c
    _, y_off = ev(q_late, imp.qd, s.theta_c + 1e-6)
    assert not np.allclose(y_on, y_off)  # h_c's offsets are gone past theta_c


def test_the_event_law_changes_the_gait_only_off_the_orbit(model, lib):
    fb = design_event_feedback(model, lib.gaits[:1], lib.fixed_points[:1])
    law = HZDLaw(model, 100.0, 20.0, fb)
    g, z = lib.gaits[0], lib.fixed_points[0]
    assert law.stride_gait(g, z) is g
    assert law.stride_gait(g, z + [0.05, 0.0]) is not g
    assert HZDLaw(model, 100.0, 20.0).stride_gait(g, z + [0.05, 0.0]) is g
    assert law.surface(g) is law.surface(g)  # built once per gait
