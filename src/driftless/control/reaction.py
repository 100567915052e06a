"""The reaction within a step (issue 28, item 2; docs/push_recovery.md): a push is detected from
the measured state, and the step's outputs are re-targeted from there.

A push makes the measured state jump: the outputs' velocity error y' = dq_a/dt - dh/dtheta theta'
jumps with it while y (a function of q) does not. The walker measures the state on both sides of
every instant where its plant's state can jump (an impulse on our model; a push's force window in
MuJoCo) and asks ``Reaction.react``; a jump of ||y'||_inf above ``detect_rad_s`` re-targets the
step (``hzd.StepOutputs.retargeted``): the rest of h_d + h_s unchanged, and a new h_c from the
measured state that vanishes at ``corr_frac`` of the rest of the step (or at one of
``alternatives``, the first the controller's model predicts this step and the next to stand
with, when ``corr_frac`` is predicted to fall). A push with less than
``min_rest`` of the step left is not re-targeted: an h_c squeezed into the last few percent of a
step asks for accelerations (and ground forces) the foot cannot give, so the PD terms take it to the
touchdown and the next step's h_c absorbs the rest. Without it the PD terms
chase the jump with kp, kd (a torque spike, and the ground's force leaves the friction cone a step
or two later); with it the outputs return along a path. The step still ends on an impact, which
the next step's h_c absorbs. An unpushed walk never jumps, so its orbit is the library's, bit for
bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.chain import THETA_GRAD
from ..schema import Section, bounded
from .hzd import StepOutputs, theta_of
from .placement import Placement


@dataclass(frozen=True)
class RecoveryConfig(Section):
    """``[recovery]``: ``enabled`` turns the reaction within the step on (the default: it keeps
    every paper figure, which are of unpushed walks); a jump of ||y'||_inf above
    ``detect_rad_s`` (rad/s) is a push; the re-targeted h_c vanishes at ``corr_frac`` of the rest
    of the step, or, when the controller's model predicts that this step or the next falls so, at
    the first of ``alternatives`` it predicts to stand (``corr_frac`` itself when none does), and
    so at the ``impact_steps`` impacts after a push, where the gait's own h_c is predicted to fall; a
    push with less than ``min_rest`` of the step's theta range left is left to the PD terms. ``placement`` (off by default: measured, it does not help this robot;
    docs/push_recovery.md) also moves the landing point of the pushed step and of the
    ``placement_steps`` steps after it by the H-LIP law (``control.placement``, ``walk.course``),
    by at most ``max_shift_m`` per axis (m) and no nearer than ``min_width_m`` (m) to the stance
    toe sideways; the controller's predictions it compares are integrated to ``predict_rtol``."""

    enabled: bool = True
    detect_rad_s: float = bounded(0.05, 0.0, 100.0, lo_open=True)
    corr_frac: float = bounded(0.5, 0.05, 0.95)
    alternatives: tuple[float, ...] = bounded((0.7, 0.9, 0.4), 0.05, 0.95)
    impact_steps: int = bounded(2, 0, 10)
    min_rest: float = bounded(0.1, 0.0, 0.9)
    placement: bool = False
    max_shift_m: float = bounded(0.15, 0.0, 0.4)
    min_width_m: float = bounded(0.1, 0.0, 0.5)
    placement_steps: int = bounded(1, 0, 10)
    predict_rtol: float = bounded(1e-8, 1e-12, 1e-4)


@dataclass(frozen=True)
class Reaction:
    """The reaction of ``RecoveryConfig`` (module docstring); ``placement`` the foot-placement
    law, or None."""

    config: RecoveryConfig
    placement: Placement | None = None

    @classmethod
    def of(cls, config: RecoveryConfig, min_progress: float) -> "Reaction":
        """The reaction of ``config``, its placement bounded by the touchdown rule's least
        progress ``min_progress`` (``[execute] min_touchdown_progress``)."""
        c = config
        return cls(c, Placement(c.max_shift_m, c.min_width_m, min_progress) if c.placement else None)

    def react(self, outputs: StepOutputs, q: np.ndarray, qd_before: np.ndarray, qd_after: np.ndarray,
              step_range: tuple[float, float]) -> list[StepOutputs] | None:
        """The re-targeted outputs if (q, qd_before) -> (q, qd_after) is a push, else None: one
        per h_c length, ``corr_frac`` and then each of ``alternatives`` (the law picks among
        them, ``law.StepLaw.react``).

        Args:
            outputs: the step's outputs now (perhaps re-targeted already).
            q: the configuration (it does not jump); qd_before, qd_after: the measured velocity
                on both sides of the instant (rad/s).
            step_range: (theta+, theta-) of the whole step (rad), which ``min_rest`` is a
                fraction of.
        Returns:
            list of StepOutputs, or None (no push detected; theta' no longer positive: a walk
            that rolls back is not re-targeted; or less than ``min_rest`` of the step left).
        """
        jump = outputs.output(q, qd_after - qd_before)[1]  # y' is linear in qd at a fixed q
        if np.max(np.abs(jump)) <= self.config.detect_rad_s:
            return None
        theta, (lo, hi) = theta_of(q), step_range
        s = (theta - lo) / (hi - lo)
        inside = outputs.theta_plus <= theta < outputs.theta_minus
        if not inside or s >= 1.0 - self.config.min_rest or float(THETA_GRAD @ qd_after) <= 0:
            return None
        return [outputs.retargeted(q, qd_after, c) for c in (self.config.corr_frac, *self.config.alternatives)]
