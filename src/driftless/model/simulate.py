"""Full-order hybrid simulation of one step: the swing dynamics (1) under a control law, with event
detection on the swing-toe height and the impact map (2)-(3) (docs/architecture.md §2, §4).

Every integrator step is checked: the stance normal force must stay positive, the friction ratio
|F_xy|/F_z below ``friction``; touching down where the guard rejects it (e.g. a scuff before
mid-step) is a clearance failure; an integration failure or running out of time is reported too.
A failure raises GaitFailure naming what failed and when; nothing is integrated through.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import GaitFailure
from .chain import THETA_GRAD
from .impact import ImpactResult, impact
from .robot import B_MATRIX, BipedModel

MAX_EVALUATIONS = 400_000  # right-hand-side calls per phase (a normal phase needs a few thousand)

# u = control(q, qd, M, h): the simulator hands the controller M(q) and h(q, qd) it computed anyway
Control = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
# (qdd, u, ground force) = dynamics(x): the closed loop, x = (q, qd)
Dynamics = Callable[[np.ndarray], tuple]


@dataclass(frozen=True)
class StepRecord:
    t: np.ndarray  # (n,) sample times
    q: np.ndarray  # (n, 9) model coordinates of this step
    qd: np.ndarray
    u: np.ndarray  # (n, 7)
    grf: np.ndarray  # (n, 3) ground force on the stance toe
    t_end: float  # time of the event that ended the phase
    q_end: np.ndarray
    qd_end: np.ndarray
    touchdown: bool  # True: ended by swing-toe touchdown; False: by ``stop`` (phase switch)
    impact: ImpactResult | None
    y: np.ndarray | None = None  # (n, 7) outputs y of (6) at the samples, where the integrator gives them


def pinocchio_dynamics(model: BipedModel, control: Control, max_cop: float = np.inf,
                       max_torque: float = np.inf) -> Dynamics:
    """The closed loop of (1) with Pinocchio's M, h and a control law, every torque held within
    the motors' limit |u_i| <= max_torque (N m) and then the ankle-roll torque u3 clipped to the
    foot: |u3| <= max_cop F_z under the plant's own ground force (m; the reference of
    ``control.closed_loop.motor_limited`` and ``foot_limited``; inf: no clip)."""
    def terms(x):
        q, qd = x[:9], x[9:]
        M, h = model.extended_terms(q, qd)
        M9, h9 = M[3:, 3:], h[3:]
        u = np.clip(np.array(control(q, qd, M9, h9), float), -max_torque, max_torque)
        X = np.linalg.solve(M9, np.column_stack([B_MATRIX, h9]))
        b, a = M[2, 3:] @ X[:, :7], h[2] - M[2, 3:] @ X[:, 7]  # F_z = a + b u
        fz = a + b @ u
        if fz > 0 and abs(u[0]) > max_cop * fz:
            sgn = np.sign(u[0])
            u[0] = sgn * max_cop * (a + b[1:] @ u[1:]) / (1 - sgn * max_cop * b[0])
        qdd = X[:, :7] @ u - X[:, 7]
        grf = M[:3, 3:] @ qdd + h[:3]
        return qdd, u, grf
    return terms


def simulate_phase(model: BipedModel, q0, qd0, dynamics: Dynamics, t0: float = 0.0, t_max: float = 5.0,
                   stop: Callable[[np.ndarray], float] | None = None,
                   touchdown_ok: Callable[[np.ndarray], bool] | None = None,
                   friction: float = 0.7, rtol: float = 1e-10, atol: float = 1e-11,
                   n_samples: int = 0, step_index: int | None = None, stepper=None) -> StepRecord:
    """Integrate the closed loop from (q0, qd0) until touchdown (then apply Delta) or until
    ``stop(q)`` rises through 0 (a phase switch, e.g. where h_c ends). ``touchdown_ok(q)`` guards
    the touchdown.

    Args:
        model: the robot.
        q0, qd0: the start state.
        dynamics: the closed loop (``pinocchio_dynamics``), integrated by SciPy's DOP853; unused
            with a ``stepper``.
        t0, t_max: start time and the longest phase (s).
        stop, touchdown_ok: the phase switch and the touchdown guard.
        friction: mu_s; rtol, atol: tolerances; n_samples: samples to record (0: the steps).
        step_index: for messages.
        stepper: a ``control.dop853.Stepper`` (the same method with compiled steps), or None.
    Returns:
        StepRecord.
    Raises:
        GaitFailure: a fall or an integration failure, named.
    """
    x0 = np.concatenate([q0, qd0])
    if stepper is not None:
        r = stepper.integrate(x0, t0, t_max, stop, n_samples, MAX_EVALUATIONS, step_index)
        hit = r.hit  # [touchdown, normal force, friction, stop]; stop False without a ``stop``
        t_end, x_end, ts, xs, us, gs, ys = r.t_end, r.x_end, r.t, r.x, r.u, r.grf, r.y
    else:
        hit, t_end, x_end, ts, xs, us, gs = _integrate(model, x0, dynamics, t0, t_max, stop, friction, rtol, atol,
                                                       n_samples, step_index)
        ys = None
    if not any(hit):
        raise GaitFailure("no_impact", f"no touchdown within {t_max} s", step=step_index, at=t_end)
    if hit[1]:
        raise GaitFailure("normal_force", f"stance normal force reached 0 at t = {t_end:.4f} s",
                          step=step_index, at=t_end)
    if hit[2]:
        raise GaitFailure("friction", f"friction ratio exceeded {friction} at t = {t_end:.4f} s",
                          step=step_index, at=t_end)
    q_end, qd_end = x_end[:9], x_end[9:]
    imp = None
    if hit[0]:
        if touchdown_ok is not None and not touchdown_ok(q_end):
            raise GaitFailure("clearance", f"swing toe touched the ground early (theta = "
                              f"{float(THETA_GRAD @ q_end):.4f} rad) at t = {t_end:.4f} s", step=step_index, at=t_end)
        vz = float(model.swing_toe_velocity(q_end, qd_end)[2])
        if vz > -1e-6:
            raise GaitFailure("scuff", f"swing toe grazed the ground (vertical speed {vz:.2g} m/s) at "
                              f"t = {t_end:.4f} s", step=step_index, at=t_end)
        imp = impact(model, q_end, qd_end)
        F = imp.impulse
        if F[2] <= 0 or np.hypot(F[0], F[1]) > friction * F[2]:
            raise GaitFailure("impact_friction", f"impact impulse {F} outside the friction cone "
                              f"(mu = {friction})", step=step_index, at=t_end)
        if imp.old_toe_velocity[2] < -1e-9:
            raise GaitFailure("liftoff", "old stance toe pushed into the ground at impact",
                              step=step_index, at=t_end)
    return StepRecord(np.asarray(ts), np.asarray(xs)[:, :9], np.asarray(xs)[:, 9:], np.asarray(us), np.asarray(gs),
                      float(t_end), q_end, qd_end, bool(hit[0]), imp, None if ys is None else np.asarray(ys))


def _integrate(model, x0, dynamics, t0, t_max, stop, friction, rtol, atol, n_samples, step_index):
    """SciPy's DOP853 on ``dynamics`` with the phase's events: (hit, t_end, x_end, t, x, u, grf)."""
    last = {}

    def terms(x):  # events and the right-hand side often ask at the same state
        key = x.tobytes()
        if key not in last:
            last.clear()
            last[key] = dynamics(x)
        return last[key]

    calls = [0]

    def f(t, x):
        calls[0] += 1
        if calls[0] > MAX_EVALUATIONS:
            raise GaitFailure("integration", f"the integrator needed over {MAX_EVALUATIONS} evaluations in "
                              f"one phase (a stiff or runaway closed loop: check the [execute] gains and "
                              f"tolerances)", step=step_index, at=t)
        qdd, _, _ = terms(x)
        return np.concatenate([x[9:], qdd])

    def toe(t, x):
        return model.swing_toe(x[:9])[2]
    toe.terminal, toe.direction = True, -1

    def normal(t, x):
        return terms(x)[2][2]
    normal.terminal, normal.direction = True, -1

    def slip(t, x):
        F = terms(x)[2]
        return friction * F[2] - np.hypot(F[0], F[1])
    slip.terminal, slip.direction = True, -1

    events = [toe, normal, slip]
    if stop is not None:
        def stop_ev(t, x):
            return stop(x[:9])
        stop_ev.terminal, stop_ev.direction = True, 1
        events.append(stop_ev)
    sol = solve_ivp(f, (t0, t0 + t_max), x0, method="DOP853", rtol=rtol, atol=atol, events=events,
                    dense_output=n_samples > 0)
    if sol.status == -1:
        raise GaitFailure("integration", f"integrator failed: {sol.message}", step=step_index, at=sol.t[-1])
    hit = [len(e) > 0 for e in sol.t_events]
    ts = np.linspace(t0, sol.t[-1], n_samples) if n_samples > 0 else sol.t
    xs = sol.sol(ts).T if n_samples > 0 else sol.y.T
    us, gs = [], []
    for x in xs:
        _, u, g = terms(x)
        us.append(u)
        gs.append(g)
    return hit, sol.t[-1], sol.y[:, -1], ts, xs, np.array(us), np.array(gs)
