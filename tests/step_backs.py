"""A step back for the tests: R1 of the shipped library pushed backward at its step's start, the
unpushed step's prediction (the target) and the walker's plan, made once per process."""

from functools import lru_cache

import numpy as np

from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.walk import ExecConfig, Frame, WalkerSpec
from driftless.walk.model_walker import pelvis_velocity_jump

LIB = load_library()


@lru_cache(maxsize=4)
def pushed_back(impulse_ns: float):
    """(walker, gait, the step's law, q0, qd0 after the push, the unpushed prediction)."""
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=0).build()
    g = LIB.gaits[0]
    st = w.reset(g, LIB.fixed_points[0])
    imp = impact(w.plant, st.q, st.qd)
    frame = Frame(st.frame.point(imp.swing_toe), not st.frame.mirrored)
    qd0 = imp.qd + pelvis_velocity_jump(w.plant, imp.q, np.array([-impulse_ns, 0.0, 0.0]), frame)
    step = w.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    return w, g, step, imp, qd0, w.predict(step, imp.q, imp.qd)


@lru_cache(maxsize=4)
def plan(impulse_ns: float):
    """The step back from R1 pushed back by ``impulse_ns`` at its step's start."""
    w, g, step, imp, qd0, _ = pushed_back(impulse_ns)
    return w.step_back_plan((step, imp.q, imp.qd), imp.q, qd0)


def pushed_walk(spec: WalkerSpec, push, strides: int = 3, primitive: int = 0):
    """A primitive of the shipped library (R1 by default) on ``spec``'s walker from z*, pushed in
    the first stride and walked ``strides`` strides: (walker, the StrideOutcomes). A fall is
    raised (``GaitFailure``)."""
    g, z = LIB.gaits[primitive], LIB.fixed_points[primitive]
    w = spec.build()
    w.reset(g, z)
    return w, [w.stride(g, push if k == 0 else None) for k in range(strides)]
