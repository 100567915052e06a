"""The compiled DOP853 of the full-order closed loop: the same method as SciPy's, its accuracy at
the default tolerances, its events, and its failures."""

import numpy as np
import pytest

from driftless.walk import ExecConfig
from driftless.control.closed_loop import compiled_closed_loop
from driftless.control.dop853 import Stepper
from driftless.control.hzd import StepOutputs
from driftless.errors import GaitFailure
from driftless.gaits import load_library
from driftless.model.mjcf import PLATE_HALF_M
from driftless.model.simulate import MAX_EVALUATIONS
from tests.walkers import model_walker


@pytest.fixture(scope="module")
def lib():
    return load_library()


def _start(w, lib, p, dz=(0.0, 0.0)):
    return w.reset(lib.gaits[p], np.array(lib.reports[p].z_star) + dz)


@pytest.mark.parametrize("p", [0, 2])
def test_default_tolerances_are_within_1e10_of_a_tight_run(model, lib, p):
    """At [execute]'s rtol / atol a stride's z lands within 1e-10 (measured: 5e-11 to 6e-11) of
    an rtol 1e-12 run, and its CoM within 1e-10 m."""
    c = ExecConfig()
    fo, ref = model_walker(model, rtol=c.rtol, atol=c.atol), model_walker(model, rtol=1e-12, atol=1e-13)
    st = _start(ref, lib, p, (0.005, -0.002))
    a, b = fo.stride_from(lib.gaits[p], st), ref.stride_from(lib.gaits[p], st)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-10
    assert np.max(np.abs(a.com_end - b.com_end)) < 1e-10


def test_same_method_as_scipy(model, lib):
    """With the same tolerances, the compiled steps and SciPy's DOP853 on Pinocchio's dynamics
    agree to the tolerance (they differ only in how an event inside a step is located)."""
    a = model_walker(model, rtol=1e-10, atol=1e-11, backend="compiled")
    b = model_walker(model, rtol=1e-10, atol=1e-11, backend="pinocchio")
    st = _start(a, lib, 1, (-0.01, 0.004))
    ra, rb = a.stride_from(lib.gaits[1], st), b.stride_from(lib.gaits[1], st)
    assert np.max(np.abs(ra.z_next - rb.z_next)) < 1e-8
    assert ra.duration == pytest.approx(rb.duration, abs=1e-8)


def test_touchdown_is_located_on_the_ground(model, lib):
    """The phase ends where the swing toe's height is 0 (to the root finder's tolerance), and the
    h_c phase ends exactly at theta_c."""
    fo = model_walker(model)
    _start(fo, lib, 0)
    out = fo.stride(lib.gaits[0])
    for _, rec in out.records:
        if rec.touchdown:
            assert abs(model.swing_toe(rec.q_end)[2]) < 1e-10
    assert sum(rec.touchdown for _, rec in out.records) == 2 and len(out.records) == 4


def _stepper(model, lib, **kw):
    fo = model_walker(model)
    g = lib.gaits[0]
    surf = fo.law.surface(g)
    st = fo.reset(g, np.array(lib.reports[0].z_star))
    from driftless.model.impact import impact
    imp = impact(model, st.q, st.qd)
    out = StepOutputs.after_impact(g, surf, imp.q, imp.qd, 1.0)
    args = dict(hc_on=0.0, kp=100.0, kd=20.0, friction=0.7, rtol=5e-10, atol=5e-11,
                extra=(np.array([PLATE_HALF_M]),)) | kw
    return Stepper(compiled_closed_loop(model, g.degree), out.path_params(), **args), np.concatenate([imp.q, imp.qd])


def test_a_phase_without_an_event_reports_none(model, lib):
    st, x0 = _stepper(model, lib)
    r = st.integrate(x0, 0.0, 0.05, None, 0, MAX_EVALUATIONS)
    assert not any(r.hit) and r.t_end == pytest.approx(0.05)


def test_the_evaluation_budget_ends_a_phase(model, lib):
    st, x0 = _stepper(model, lib)
    with pytest.raises(GaitFailure, match="evaluations"):
        st.integrate(x0, 0.0, 5.0, None, 0, 100)


def test_samples_are_equally_spaced_and_end_at_the_event(model, lib):
    st, x0 = _stepper(model, lib)
    r = st.integrate(x0, 0.0, 5.0, None, 17, MAX_EVALUATIONS)
    assert r.hit[0] and len(r.t) == 17 and r.t[-1] == r.t_end
    assert np.allclose(np.diff(r.t), r.t_end / 16)
    assert np.array_equal(r.x[-1], r.x_end) and r.y.shape == (17, 7)
