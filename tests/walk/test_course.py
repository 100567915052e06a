"""The unpushed course and the foot placement in the walkers (``walk.course``): an unpushed walk
is never touched, the course carried over a touchdown is the walk's own, and a pushed step lands
where the law chose, on our model and in MuJoCo."""

import dataclasses
import math

import numpy as np
import pytest

from driftless.control.hzd import theta_of
from driftless.control.placement import Placement
from driftless.control.reaction import RecoveryConfig
from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.walk import ExecConfig, WalkerSpec
from driftless.walk.course import Course, at_touchdown
from driftless.walk.push import Push

LIB = load_library()
SPEC = WalkerSpec(LIB.robot, ExecConfig(), samples=0, recovery=RecoveryConfig(placement=True))
OFF = WalkerSpec(LIB.robot, ExecConfig(), samples=0)
# a push the placement answers with a landing moved by a centimetre (R1, 3 N s to the left at the step's start)
PUSH = Push(0, 0.0, (0.0, 3.0))


def test_the_course_carried_over_a_touchdown_is_the_walks_own():
    """A course started from a state of the unpushed walk, carried over its touchdown (predicted
    impact, the next step's h_c), predicts the next step's pre-impact state as the walk reaches it
    (to the prediction's tolerance), and asks for no change of the landing."""
    w = SPEC.build()
    g = LIB.gaits[1]
    st = w.reset(g, LIB.fixed_points[1])
    out = w.stride_from(g, st)
    rest = out.records[1][1]  # the first step after h_c: it ends at the touchdown
    imp = impact(w.plant, st.q, st.qd)
    step = w.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    i = len(rest.t) // 2
    q, qd = rest.q[i], rest.qd[i]
    course = Course(step, q, qd, w.predict(step, q, qd), 1)
    assert np.max(np.abs(course.predicted[1] - rest.qd_end)) < 1e-6
    nxt = impact(w.plant, rest.q_end, rest.qd_end)
    law, carried = at_touchdown(course, w.law.begin_step(g, g, nxt.q, nxt.qd, -1.0), g, g, nxt.q, nxt.qd, -1.0,
                                w.predict)
    assert carried.steps_left == 0 and theta_of(carried.q) == pytest.approx(theta_of(nxt.q), abs=1e-7)
    assert np.max(np.abs(carried.predicted[1] - out.state.qd)) < 1e-5
    assert law.outputs.theta_minus == w.law.surface(g).theta_minus  # no change of the landing
    assert at_touchdown(carried, law, g, g, nxt.q, nxt.qd, -1.0, w.predict) == (law, None)  # the course is over


def test_an_unpushed_walk_is_the_same_bits_with_the_placement_on():
    g, z = LIB.gaits[1], LIB.fixed_points[1]
    a, b = SPEC.build(), OFF.build()
    a.reset(g, z), b.reset(g, z)
    for _ in range(2):
        oa, ob = a.stride(g), b.stride(g)
        assert np.array_equal(oa.z_next, ob.z_next) and np.array_equal(oa.com_end, ob.com_end)


def _pushed_landings(spec, returns_of=None):
    """The touchdown points (stance foot's frame) of the pushed stride, and the landings chosen
    (recorded with the ``returns_of`` fixture, when given)."""
    chosen = returns_of(Placement, "landing") if returns_of is not None else []
    w = spec.build()
    g = LIB.gaits[0]
    w.reset(g, LIB.fixed_points[0])
    out = w.stride(g, PUSH)
    w.stride(g)
    toes = []
    for _, r in out.records:
        if r.touchdown:
            c, s = math.cos(r.q_end[0]), math.sin(r.q_end[0])
            toes.append(np.array([[c, s], [-s, c]]) @ w.law.model.swing_toe(r.q_end)[:2])
    return toes, chosen


@pytest.mark.parametrize("engine", ["model", "mujoco"])
def test_a_pushed_step_lands_where_the_placement_chose(engine, returns_of):
    """The pushed step's toe touches down on the chosen point (to the tracking of the outputs),
    a centimetre from where it lands without the placement: the law acts, and the swing leg's
    outputs carry it out."""
    on, chosen = _pushed_landings(dataclasses.replace(SPEC, engine=engine), returns_of)
    off, _ = _pushed_landings(dataclasses.replace(OFF, engine=engine))
    assert chosen and chosen[0] is not None
    tol = 1e-4 if engine == "model" else 2e-3  # measured 1.4e-6 and 5e-4 m (MuJoCo: its own contact)
    assert np.max(np.abs(on[0] - chosen[0].toe[:2])) < tol
    assert np.max(np.abs(on[0] - off[0])) > 0.005

