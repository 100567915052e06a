"""The full-order closed loop integrated by DOP853 with each step compiled: one C call per step.

SciPy's ``solve_ivp(method="DOP853")`` calls the right-hand side from Python twelve times a step
and runs its step loop and event checks in Python; for the 18-state closed loop that overhead is
most of a stride's time. Here one compiled function (``step_function``) takes a whole step of the
same method: the 12 stages of Dormand and Prince's 8th-order pair (coefficients from SciPy), the
first-same-as-last evaluation, both error estimates, and at the new state the ground force, the
inputs, the outputs y and the swing-toe height. ``Stepper`` drives it with SciPy's error norm,
step-size control (safety 0.9, factors 0.2..10, exponent -1/8) and starting step, so it takes the
same steps at the same tolerances. Events (swing-toe touchdown, normal force and friction limits, a
phase switch in theta) are checked at every step end in their direction, as SciPy does, and
located by re-stepping from the step's start with a shorter step (Brent's method on the step
length), which is as accurate as the step itself; samples inside a step are taken the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from ..errors import GaitFailure
from scipy.integrate._ivp import dop853_coefficients as dop
from .codegen import FastCall

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0  # SciPy's step-size control
ERROR_EXPONENT = -1.0 / 8.0  # -1 / (error estimator order 7 + 1)
STAGES = 12  # right-hand-side evaluations per step (the 13th is the next step's first)
EVENT_XTOL = 1e-12  # s: where an event is located (the state moves ~1 m/s: 1e-12 m)
DIRECTIONS = (-1, -1, -1, 1)  # toe height falls, F_z falls, friction margin falls, theta passes theta_c


def step_function(closed_loop: ca.Function) -> ca.Function:
    """One DOP853 step of ``closed_loop`` (x, P, hc_on, kp, kd) -> (xd, grf, u, y, toe).

    Args:
        closed_loop: the closed loop's CasADi function; inputs after its first five (a plant's
            parameters) become inputs of the step, after mu.
    Returns:
        CasADi Function (x, f0, h, P, hc_on, kp, kd, rtol, atol, mu, *extra) -> (x_new, f_new, err,
        events, grf, u, y) with f0 = xd(x), f_new = xd(x_new), err SciPy's DOP853 error norm of the
        step and events (toe height, F_z, mu F_z - |F_xy|) at x_new.
    """
    S = dop.N_STAGES
    A, B, E3, E5 = dop.A[:S, :S], dop.B, dop.E3, dop.E5
    x, f0, h = ca.MX.sym("x", 18), ca.MX.sym("f0", 18), ca.MX.sym("h")
    P = ca.MX.sym("P", closed_loop.size1_in(1))
    on, kp, kd = ca.MX.sym("hc_on"), ca.MX.sym("kp"), ca.MX.sym("kd")
    rtol, atol, mu = ca.MX.sym("rtol"), ca.MX.sym("atol"), ca.MX.sym("mu")
    extra = [ca.MX.sym(closed_loop.name_in(i), closed_loop.size1_in(i)) for i in range(5, closed_loop.n_in())]
    K = [f0]
    for s in range(1, S):
        dx = sum(float(A[s, j]) * K[j] for j in range(s) if A[s, j] != 0)
        K.append(closed_loop(x + h * dx, P, on, kp, kd, *extra)[0])
    xn = x + h * sum(float(B[j]) * K[j] for j in range(S) if B[j] != 0)
    fn, grf, u, y, toe = closed_loop(xn, P, on, kp, kd, *extra)
    K.append(fn)
    scale = atol + ca.fmax(ca.fabs(x), ca.fabs(xn)) * rtol
    n5 = ca.sumsqr(sum(float(E5[j]) * K[j] for j in range(S + 1) if E5[j] != 0) / scale)
    n3 = ca.sumsqr(sum(float(E3[j]) * K[j] for j in range(S + 1) if E3[j] != 0) / scale)
    err = ca.if_else(n5 + n3 == 0, 0, ca.fabs(h) * n5 / ca.sqrt((n5 + 0.01 * n3) * 18))
    events = ca.vertcat(toe[2], grf[2], mu * grf[2] - ca.sqrt(grf[0] ** 2 + grf[1] ** 2))
    return ca.Function("dop853_step", [x, f0, h, P, on, kp, kd, rtol, atol, mu, *extra],
                       [xn, fn, err, events, grf, u, y])


_CALLS: dict = {}


def _fast_calls(functions: dict):
    """One pair of FastCalls per compiled library, shared by its Steppers (used one at a time:
    each loads its constants when it starts integrating)."""
    key = id(functions["dop853_step"])
    if key not in _CALLS:
        _CALLS[key] = (FastCall(functions["closed_loop"]), FastCall(functions["dop853_step"]))
    return _CALLS[key]


@dataclass
class PhaseResult:
    """What one integrated phase gives ``model.simulate.simulate_phase`` (samples in rows)."""

    hit: list  # [touchdown, normal force, friction, stop] events that ended the phase
    t_end: float
    x_end: np.ndarray
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    grf: np.ndarray
    y: np.ndarray


class Stepper:
    """DOP853 with compiled steps for one step's closed loop (fixed P, h_c switch and gains).

    Args:
        functions: the compiled ``closed_loop`` and ``dop853_step`` (``closed_loop.compiled_closed_loop``,
            or ``compiled_foreign_closed_loop`` with the plant's parameters in ``extra``).
        P: the path parameters; hc_on: 1 while h_c acts; kp, kd: the PD gains.
        friction: mu_s of the friction-margin event.
        rtol, atol: tolerances, as SciPy's.
        extra: the closed loop's further constant inputs (a plant's parameter vector).
    """

    def __init__(self, functions: dict, P, hc_on: float, kp: float, kd: float, friction: float,
                 rtol: float, atol: float, extra: tuple = ()):
        self._cl, self._st = _fast_calls(functions)
        self.P, self.on, self.kp, self.kd = np.asarray(P, float), float(hc_on), float(kp), float(kd)
        self.friction, self.rtol, self.atol = friction, rtol, atol
        self.extra = tuple(np.asarray(e, float) for e in extra)
        self.evaluations = 0

    def _load(self):
        """Put the constant inputs into the (shared) call buffers; each call then sets only (x, f0, h)."""
        self._cl(np.zeros(18), self.P, self.on, self.kp, self.kd, *self.extra)
        self._st(np.zeros(18), np.zeros(18), 0.0, self.P, self.on, self.kp, self.kd, self.rtol, self.atol,
                 self.friction, *self.extra)

    def rhs(self, x):
        """(xd, grf, u, y, toe) at x, copied."""
        self.evaluations += 1
        return [r.copy() for r in self._cl(x)]

    def step(self, x, f0, h: float, stop):
        """(x_new, f_new, err, events, grf, u, y) of one step of length h, copied; the events
        with ``stop``'s value appended."""
        self.evaluations += STAGES
        xn, fn, err, ev, grf, u, y = self._st(x, f0, h)
        xn = xn.copy()
        ev = np.append(ev, stop(xn[:9])) if stop is not None else ev.copy()
        return xn, fn.copy(), float(err[0]), ev, grf.copy(), u.copy(), y.copy()

    def _events(self, x, grf, toe, stop) -> np.ndarray:
        g = [toe[2], grf[2], self.friction * grf[2] - np.hypot(grf[0], grf[1])]
        return np.array(g + ([stop(x[:9])] if stop is not None else []))

    def _first_step(self, x0, f0, span: float) -> float:
        """SciPy's starting step (Hairer, Norsett and Wanner, II.4) for order 7."""
        scale = self.atol + np.abs(x0) * self.rtol
        d0, d1 = np.sqrt(np.mean((x0 / scale) ** 2)), np.sqrt(np.mean((f0 / scale) ** 2))
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, span)
        f1 = self.rhs(x0 + h0 * f0)[0]
        d2 = np.sqrt(np.mean(((f1 - f0) / scale) ** 2)) / h0
        h1 = max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15 else (0.01 / max(d1, d2)) ** (1 / 8)
        return min(100 * h0, h1, span)

    def integrate(self, x0, t0: float, t_max: float, stop: Callable | None, n_samples: int,
                  max_evaluations: int, step_index: int | None = None) -> PhaseResult:
        """Integrate from (t0, x0) until the first event or t0 + t_max.

        Args:
            x0: the state (q, qd).
            t0: start time (s); t_max: the longest phase (s).
            stop: a phase-switch function of q rising through 0, or None.
            n_samples: equally spaced samples to record (0: the accepted steps).
            max_evaluations: right-hand-side evaluations allowed.
            step_index: for messages.
        Returns:
            PhaseResult (``hit`` all False when no event came before t0 + t_max).
        Raises:
            GaitFailure: the step size fell below its floor, or the evaluation budget ran out.
        """
        self._load()
        t_bound = t0 + t_max
        t, x = t0, np.asarray(x0, float)
        f, grf, u, y, toe = self.rhs(x)
        g = self._events(x, grf, toe, stop)
        dirs = np.array(DIRECTIONS[:len(g)])
        acc = [(t, x, f, grf, u, y)]  # accepted points
        h_abs = self._first_step(x, f, t_bound - t0)
        while t < t_bound:
            min_step = 10 * abs(np.nextafter(t, np.inf) - t)
            rejected = False
            while True:
                if h_abs < min_step:
                    raise GaitFailure("integration", f"integrator failed: step size {h_abs:.3g} s below its floor",
                                      step=step_index, at=t)
                if self.evaluations > max_evaluations:
                    raise GaitFailure("integration", f"the integrator needed over {max_evaluations} evaluations "
                                      "in one phase (a stiff or runaway closed loop: check the [execute] gains "
                                      "and tolerances)", step=step_index, at=t)
                h = min(h_abs, t_bound - t)
                xn, fn, err, gn, grf, u, y = self.step(x, f, h, stop)
                if err < 1:
                    factor = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                    h_abs *= min(1.0, factor) if rejected else factor
                    break
                h_abs *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                rejected = True
            if not np.all(np.isfinite(xn)):
                raise GaitFailure("integration", "integrator failed: the state is no longer finite",
                                  step=step_index, at=t)
            fired = np.where(dirs < 0, (g >= 0) & (gn <= 0), (g <= 0) & (gn >= 0))
            if fired.any():
                return self._finish(acc, x, f, t, h, g, gn, fired, stop, n_samples)
            t, x, f, g = t + h, xn, fn, gn
            acc.append((t, x, f, grf, u, y))
        return self._finish(acc, x, f, t, 0.0, g, g, np.zeros(len(g), bool), stop, n_samples)

    def _finish(self, acc, x, f, t, h, g, gn, fired, stop, n_samples) -> PhaseResult:
        """Locate the first event inside the last step and gather the samples."""
        tau, hit = 0.0, np.zeros(4, bool)
        if fired.any():
            def value(i):
                return lambda s: self._at(x, f, s, stop)[1][i]
            roots = {i: (h if gn[i] == 0 else 0.0 if g[i] == 0 else
                         brentq(value(i), 0.0, h, xtol=EVENT_XTOL, rtol=4 * np.finfo(float).eps))
                     for i in np.flatnonzero(fired)}
            tau = min(roots.values())
            for i, r in roots.items():
                hit[i] = r <= tau
        t_end = t + tau
        pts = acc if tau == 0 else acc + [(t_end, *self._at(x, f, tau, stop)[0])]
        end = pts[-1]
        if n_samples > 0:
            ts = np.linspace(acc[0][0], t_end, n_samples)
            starts = np.array([p[0] for p in pts])
            rows = []
            for ti in ts:
                k = min(int(np.searchsorted(starts, ti, side="right")) - 1, len(pts) - 1)
                if ti == pts[k][0]:
                    rows.append(pts[k])
                else:
                    rows.append((ti, *self._at(pts[k][1], pts[k][2], ti - pts[k][0], stop)[0]))
            pts = rows
        col = list(zip(*pts))
        return PhaseResult(list(hit), float(t_end), end[1], np.array(col[0]), np.array(col[1]), np.array(col[4]),
                           np.array(col[3]), np.array(col[5]))

    def _at(self, x, f, s: float, stop):
        """The state s seconds into a step from (x, f): ((x, f, grf, u, y), event values)."""
        if s == 0.0:
            _, grf, u, y, toe = self.rhs(x)
            return (x, f, grf, u, y), self._events(x, grf, toe, stop)
        xn, fn, _, ev, grf, u, y = self.step(x, f, s, stop)
        return (xn, fn, grf, u, y), ev
