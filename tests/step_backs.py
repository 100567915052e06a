"""A step back for the tests: R1 of the shipped library pushed backward at its step's start, the
unpushed step's prediction (the target) and the plan, made once per process."""

from functools import lru_cache

import numpy as np

from driftless.control.step_back import StepBackConfig, plan_step_back
from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.walk import ExecConfig, Frame, WalkerSpec
from driftless.walk.model_walker import pelvis_velocity_jump

LIB = load_library()


@lru_cache(maxsize=4)
def pushed_back(impulse_ns: float):
    """(walker, gait, q0, qd0 after the push, the unpushed prediction, its samples t, q, qd)."""
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=0).build()
    g = LIB.gaits[0]
    st = w.reset(g, LIB.fixed_points[0])
    imp = impact(w.plant, st.q, st.qd)
    frame = Frame(st.frame.point(imp.swing_toe), not st.frame.mirrored)
    qd0 = imp.qd + pelvis_velocity_jump(w.plant, imp.q, np.array([-impulse_ns, 0.0, 0.0]), frame)
    step = w.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    samples: list = []
    unpushed = w._prediction()._step(step, imp.q, imp.qd, Frame(np.zeros(3), False), 0.0, samples, 0, None)[0]
    t = np.concatenate([r.t for _, r in samples])
    keep = np.concatenate([[True], np.diff(t) > 1e-9])
    q = np.vstack([r.q for _, r in samples])[keep]
    qd = np.vstack([r.qd for _, r in samples])[keep]
    return w, g, imp.q, qd0, unpushed, (t[keep], q, qd)


@lru_cache(maxsize=4)
def plan(impulse_ns: float):
    """The step back from R1 pushed back by ``impulse_ns`` at its step's start."""
    w, g, q0, qd0, unpushed, (t, q, qd) = pushed_back(impulse_ns)
    return plan_step_back(LIB.robot, q0, qd0, unpushed.q_end, unpushed.qd_end, t, q, qd, 0.06, 150.0, StepBackConfig())
