"""The reaction within a step (issue 28, item 2; docs/push_recovery.md): a push is detected from
the measured state, and the step's outputs are re-targeted from there.

A push makes the measured state jump: the outputs' velocity error y' = dq_a/dt - dh/dtheta theta'
jumps with it while y (a function of q) does not. The walker measures the state on both sides of
every instant where its plant's state can jump (an impulse on our model; a push's force window in
MuJoCo) and asks ``Reaction.react``; a jump of ||y'||_inf above ``detect_rad_s`` re-targets the
step (``hzd.StepOutputs.retargeted``): the rest of h_d + h_s unchanged, and a new h_c from the
measured state that vanishes at ``corr_frac`` of the rest of the step (or at one of
``alternatives``, or with the step's landing moved by one of the shifts ``landing_dx_m`` x
``landing_dy_m``: the first with which the controller's model predicts this step and the
``forecast_steps`` - 1 after it to stand, keep theta' above the stall margins and hold the outputs
within ``max_tracking_error_rad`` of their path, ``RecoveryConfig``). A push with less than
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

from ..errors import ConfigError
from ..model.chain import THETA_GRAD
from ..schema import Section, bounded
from .hzd import StepOutputs, theta_of
from .placement import Placement


@dataclass(frozen=True)
class RecoveryConfig(Section):
    """``[recovery]``: ``enabled`` turns the reaction within the step on (the default: it keeps every
    paper figure, which are of unpushed walks); a jump of ||y'||_inf above ``detect_rad_s`` (rad/s) is
    a push. The walker re-targets the rest of the pushed step with a path picked by the controller's
    model: each of h_c vanishing at ``corr_frac`` of the rest of the step and at each of
    ``alternatives``, then, with each of those h_c lengths, the step's landing moved by each (dx, dy)
    of ``landing_dx_m`` x ``landing_dy_m`` but (0, 0) (m, forward and lateral in the stance foot's
    frame, nearest first; ``control.placement.shifted_landings``; empty lists: no shift), and last the
    step's own law as it was; the first that the model predicts to stand for the rest of this step and
    the ``forecast_steps`` - 1 steps after it (each the one the impact steadying would take) with
    theta' kept at or above ``prefer_thetadot_rad_s`` (rad/s, a stall margin, judged on this step and
    the next: the library's gaits are optimised to keep 0.3, ``[gaits] min_thetadot``) and its outputs
    within ``max_tracking_error_rad`` (rad, over this step and the next: a path the model holds) is
    taken, else the first tracked one that keeps ``min_thetadot_rad_s`` (rad/s, the least margin), else
    the first untracked one that keeps the preferred margin, else the first untracked one that keeps
    the least, else the one that stands with the most theta', else the first that lands, else the
    latest fall (``control.law._pick``). So too at the ``impact_steps`` impacts after a push, the
    gait's own step first. A push with less than ``min_rest`` of the step's theta range left is left to
    the PD terms. ``placement`` (off by default: measured, it does not help this robot;
    docs/push_recovery.md) moves the landing point of the pushed step and of the ``placement_steps``
    steps after it by the H-LIP law as well (``control.placement``, ``walk.course``), by at most
    ``max_shift_m`` per axis (m) and no nearer than ``min_width_m`` (m) to the stance toe sideways; the
    controller's predictions are integrated to ``predict_rtol``. ``step_back`` (off by default: each
    one is a trajectory optimisation, about 40 s for a process's first, whose problem it builds, and
    10-15 s for a later one) answers a push after which the model predicts the step, on the picked
    path, to fall, or, pushed before mid-stance, to pass with theta' below ``step_back_below_rad_s``
    (rad/s; 0: only a predicted fall; measured, MuJoCo's walks pushed by 2 N s that the model predicts
    to pass below 0.2 rad/s stall, and those above stand; docs/push_recovery.md): a planned catch
    behind, double support and a re-step onto the step's unpushed pre-impact state
    (``control.step_back``, ``walk.step_back``; in MuJoCo ``walk.mujoco_step_back``), its contact
    forces planned within a friction cone of ``step_back_mu`` (at most the walker's mu_s); a near
    stall's re-step is planned to keep ``prefer_thetadot_rad_s`` where such a plan passes its checks
    (``walk.step_back.restep_floors``)."""

    enabled: bool = True
    detect_rad_s: float = bounded(0.05, 0.0, 100.0, lo_open=True)
    corr_frac: float = bounded(0.5, 0.05, 0.95)
    alternatives: tuple[float, ...] = bounded((0.7, 0.9, 0.4), 0.05, 0.95)
    impact_steps: int = bounded(4, 0, 10)
    min_rest: float = bounded(0.1, 0.0, 0.9)
    placement: bool = False
    max_shift_m: float = bounded(0.15, 0.0, 0.4)
    min_width_m: float = bounded(0.1, 0.0, 0.5)
    placement_steps: int = bounded(1, 0, 10)
    predict_rtol: float = bounded(1e-8, 1e-12, 1e-4)
    landing_dx_m: tuple[float, ...] = bounded((-0.1, -0.05, 0.0, 0.05, 0.1), -0.3, 0.3)
    landing_dy_m: tuple[float, ...] = bounded((-0.05, 0.0, 0.05), -0.2, 0.2)
    min_thetadot_rad_s: float = bounded(0.2, 0.0, 10.0)
    forecast_steps: int = bounded(4, 1, 6)
    prefer_thetadot_rad_s: float = bounded(0.3, 0.0, 10.0)
    max_tracking_error_rad: float = bounded(0.12, 0.0, 10.0, lo_open=True)
    step_back: bool = False
    step_back_mu: float = bounded(0.6, 0.0, 2.0, lo_open=True)
    step_back_below_rad_s: float = bounded(0.2, 0.0, 10.0)

    def check(self, prefix: str = ""):
        """The preferred stall margin is at least the least one.

        Args:
            prefix: prepended to field names in messages.
        Raises:
            ConfigError: ``prefer_thetadot_rad_s`` below ``min_thetadot_rad_s``.
        """
        if self.prefer_thetadot_rad_s < self.min_thetadot_rad_s:
            raise ConfigError(f"{prefix}prefer_thetadot_rad_s = {self.prefer_thetadot_rad_s} is below "
                              f"{prefix}min_thetadot_rad_s = {self.min_thetadot_rad_s}: the preferred stall margin "
                              "cannot be the smaller", prefix + "prefer_thetadot_rad_s", self.prefer_thetadot_rad_s)


@dataclass(frozen=True)
class Reaction:
    """The reaction of ``RecoveryConfig`` (module docstring); ``placement`` the foot-placement
    law, or None; ``min_progress`` the touchdown rule's least progress in theta, which a shifted
    landing must pass."""

    config: RecoveryConfig
    placement: Placement | None = None
    min_progress: float = 0.5

    @classmethod
    def of(cls, config: RecoveryConfig, min_progress: float) -> "Reaction":
        """The reaction of ``config``, its placement and landing shifts bounded by the touchdown
        rule's least progress ``min_progress`` (``[execute] min_touchdown_progress``)."""
        c = config
        return cls(c, Placement(c.max_shift_m, c.min_width_m, min_progress) if c.placement else None, min_progress)

    @property
    def shifts(self) -> list[tuple[float, float]]:
        """The landing shifts (dx, dy) (m) tried where no h_c length stands, nearest first (ties
        in the order of the lists); (0, 0) left out."""
        grid = [(dx, dy) for dx in self.config.landing_dx_m for dy in self.config.landing_dy_m if (dx, dy) != (0.0, 0.0)]
        return sorted(dict.fromkeys(grid), key=lambda d: float(np.hypot(*d)))

    @property
    def lengths(self) -> tuple[float, ...]:
        """The h_c lengths tried, in order: ``corr_frac``, then ``alternatives``."""
        return (self.config.corr_frac, *self.config.alternatives)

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
        return [outputs.retargeted(q, qd_after, c) for c in self.lengths]
