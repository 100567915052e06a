"""The MuJoCo walker: the HZD law on an independent physics engine (docs/mujoco.md).

The plant is MuJoCo's (``mujoco_plant.MujocoBiped``); only the controller uses our model. At every
simulation step the walker:

1. reads the stance-pinned model coordinates (q, qd) of (1) from MuJoCo's state;
2. evaluates the step's law (``control.law.StepLaw.evaluator``: u* plus PD of the controller's
   compiled closed loop, h_c switched at theta_c) and applies it to the motors; the stance
   ankle-roll torque u3 is saturated so the centre of pressure stays on the plate
   (``[mujoco] cop_margin``); the swing foot's three joints are held level by PD
   (``[mujoco] foot_hold_*``), the stance foot's yaw and pitch get no torque;
3. switches stance when the swing plate's contact normal force exceeds ``[mujoco] touchdown_n``
   after the step's least progress in theta: the law of the next step (h_c) is built from our
   rigid impact map applied to the measured pre-impact state.

A push is a force on the pelvis over ``[mujoco] push_steps`` simulation steps, applied when the
measured theta first reaches the push's phase; MuJoCo's own dynamics (contact included) take it.

Falls: hips below ``fall_height_fraction`` of the leg, a stance plate that slides more than
``slip_m`` from where it rests once the impact has settled (``impact_settle_s``), a stance plate
that carries no load for ``lift_s``, a step that does not end within ``step_timeout_s``, or a
simulation that becomes unstable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..control.gait import GaitParams
from ..control.hzd import theta_of
from ..control.law import HZDLaw, StepLaw
from ..errors import GaitFailure
from ..model.impact import impact
from ..model.params import RobotParams
from ..model.robot import BipedModel
from ..model.simulate import StepRecord
from .model_walker import initial_state
from .mujoco_plant import OTHER_LEG, MujocoBiped
from .outcome import Frame, PushRecord, StrideOutcome, WalkState
from .push import Push
from .walker import OwnState
from .settings import ExecConfig, MujocoConfig


@dataclass
class _StepRun:
    """What one step records: samples (t, q, qd, u, grf, y), its largest |y|, the qd measured
    ``impact_settle_s`` into the step, and a push's bookkeeping."""

    t: list = field(default_factory=list)
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    u: list = field(default_factory=list)
    grf: list = field(default_factory=list)
    y: list = field(default_factory=list)
    ymax: float = 0.0
    settled: np.ndarray | None = None
    push: PushRecord | None = None

    def record(self, frame: Frame, t, q, qd, u, grf_world, y):
        self.t.append(t)
        self.q.append(q)
        self.qd.append(qd)
        self.u.append(np.array(u, float))
        self.grf.append(frame.vector(grf_world))
        self.y.append(np.array(y, float))

    def step_record(self, t_end, q_end, qd_end, imp) -> StepRecord:
        def arr(xs, n):
            return np.array(xs, float).reshape(-1, n)
        return StepRecord(np.array(self.t, float), arr(self.q, 9), arr(self.qd, 9), arr(self.u, 7), arr(self.grf, 3),
                          float(t_end), q_end, qd_end, True, imp, arr(self.y, 7))


class _PushWindow:
    """A push being applied: the force over ``steps`` simulation steps, the ground's impulse summed."""

    def __init__(self, push: Push, steps: int, dt: float, plant: MujocoBiped):
        self.push, self.steps, self.dt, self.done = push, steps, dt, 0
        self.before = plant.com_velocity()
        self.ground = np.zeros(3)
        plant.push_force(push.vector, steps * dt)

    def after_step(self, plant: MujocoBiped) -> PushRecord | None:
        """Count one simulation step; the record once the force has acted for all its steps."""
        self.ground += plant.ground_force() * self.dt
        self.done += 1
        return self.finish(plant) if self.done >= self.steps else None

    def finish(self, plant: MujocoBiped) -> PushRecord:
        plant.clear_push()
        frac = self.done / self.steps
        return PushRecord(self.push, frac * self.push.vector, self.before, plant.com_velocity(), self.ground.copy(),
                          self.done * self.dt)


class MujocoWalker(OwnState):
    """Walks primitives in MuJoCo under the HZD law of the controller's model (module docstring).
    Implements ``walk.Walker``; MuJoCo's state carries on from stride to stride.

    Args:
        plant_params: the robot MuJoCo simulates (the controller's, or a plant that is not it).
        law: the controller.
        loop: the closed loop's ``ExecConfig`` (its least touchdown progress).
        config: the ``MujocoConfig``.
    """

    supports = frozenset({"push"})

    def __init__(self, plant_params: RobotParams, law: HZDLaw, loop: ExecConfig, config: MujocoConfig):
        self.law, self.config = law, config
        self.min_progress = loop.min_touchdown_progress
        self.kin = law.model if plant_params == law.model.params else BipedModel(plant_params)
        self.plant = MujocoBiped(plant_params)

    @property
    def stance(self) -> str:
        """The current stance leg: "right" when the step's frame is mirrored."""
        return "right" if self.frame.mirrored else "left"

    def reset(self, gait: GaitParams, z, pose=(0.0, 0.0, 0.0)) -> WalkState:
        """Start MuJoCo at the post-impact state that begins a plan (z, pose as a plan's root).

        Args:
            gait: the first primitive; z: (q1', theta') (rad/s); pose: (X, Y, Theta).
        Returns:
            The pre-impact WalkState (the model's) that the first ``stride`` continues from.
        """
        st = initial_state(self.law.surface(gait), self.kin, z, tuple(pose))
        imp = impact(self.kin, st.q, st.qd)
        self.frame = Frame(st.frame.point(imp.swing_toe), not st.frame.mirrored)
        self.q, self.qd = imp.q, imp.qd
        self.plant.set_state(self.q, self.qd, self.frame, self.kin, self.frame.yaw(self.kin.heading(self.q)),
                             self.config.fd_step)
        self._com_start = st.frame.point(self.kin.com(st.q))
        self._state = st
        return st

    def stride(self, gait: GaitParams, push: Push | None = None) -> StrideOutcome:
        """Two steps (+beta, then -beta) of ``gait``, continuing MuJoCo's walk.

        Args:
            gait: the primitive; push: an impulse during the stride, or None.
        Returns:
            StrideOutcome: the measured pre-impact state at the stride's end in model coordinates,
            z, CoM and heading at both ends, duration, the samples of each step.
        Raises:
            GaitFailure: a fall, named.
        """
        kin = self.kin
        t0, com_start = float(self.plant.d.time), self._com_start
        heading_start = self.frame.yaw(kin.heading(self.q))
        predicted, records, ymax, pushed, impact_error = self.qd.copy(), [], 0.0, None, float("nan")
        run = self.law.stride_gait(gait, self.state.z)
        for k, sign in enumerate((1.0, -1.0)):
            step = self.law.begin_step(gait, run, self.q, self.qd, sign)
            pre_frame = self.frame
            q_pre, qd_pre, rec = self._step(step, t0, push if push is not None and push.step == k else None)
            if k == 0 and rec.settled is not None:
                impact_error = float(np.max(np.abs(rec.settled - predicted)))
            imp = impact(self.law.model, q_pre, qd_pre)  # the controller's prediction: the next step's h_c
            records.append((pre_frame, rec.step_record(float(self.plant.d.time) - t0, q_pre, qd_pre, imp)))
            ymax, pushed = max(ymax, rec.ymax), pushed or rec.push
            self.frame = Frame(pre_frame.point(imp.swing_toe), not pre_frame.mirrored)
            self.q, self.qd = imp.q, imp.qd
        end = WalkState(q_pre, qd_pre, pre_frame)
        self._com_start = pre_frame.point(kin.com(q_pre))
        self._state = end
        return StrideOutcome(end, end.z, com_start, self._com_start, heading_start,
                             pre_frame.yaw(kin.heading(q_pre)), float(self.plant.d.time) - t0, ymax, records, kin,
                             pushed, impact_error)

    def _step(self, step: StepLaw, t0: float, push: Push | None):
        """One step from the current post-impact state until touchdown.

        Returns:
            (q, qd) pre-impact, in the step's coordinates, and the step's ``_StepRun``.
        """
        cfg, pl, stance = self.config, self.plant, self.stance
        surf = step.surface
        span = surf.theta_minus - surf.theta_plus
        earliest = surf.theta_plus + self.min_progress * span
        push_at = None if push is None else surf.theta_plus + push.phase * span
        evaluate = step.evaluator()
        swing, rec, window = OTHER_LEG[stance], _StepRun(), None
        pl.hold_swing_foot(stance, cfg.foot_hold_kd)
        dt = pl.m.opt.timestep
        settle = max(1, int(round(cfg.impact_settle_s / dt)))
        unloaded, n, toe0 = 0.0, 0, None  # toe0: where the stance plate rests once the impact has settled
        while True:
            q, qd = pl.model_state(stance, cfg.fd_step)
            if n == settle:
                rec.settled = qd.copy()
                toe0 = pl.d.xpos[pl.body[f"{stance}_foot"]].copy()
            th = theta_of(q)
            if th >= earliest and pl.plate_force(swing) > cfg.touchdown_n:
                if window is not None:
                    rec.push = window.finish(pl)
                return q, qd, rec
            u, y = evaluate(q, qd, th)
            rec.ymax = max(rec.ymax, float(np.max(np.abs(y))))
            applied = pl.apply(u, stance, cfg.cop_margin, cfg.foot_hold_kp)
            if push_at is not None and th >= push_at:
                window, push_at = _PushWindow(push, cfg.push_steps, dt, pl), None
            t_before = pl.d.time
            mujoco.mj_step(pl.m, pl.d)
            if pl.d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                raise GaitFailure("integration", f"mujoco: the simulation became unstable at t = {t_before:.3f} s")
            if window is not None and rec.push is None:
                rec.push = window.after_step(pl)
                window = None if rec.push is not None else window
            n += 1
            if n % cfg.sample_every == 0:
                rec.record(self.frame, t_before - t0, q, qd, applied, pl.ground_force(stance), y)
            self._check_fall(toe0, n * dt)
            unloaded = unloaded + dt if pl.plate_force(stance) < 1e-6 else 0.0
            if unloaded > cfg.lift_s and n * dt > cfg.lift_s:
                raise GaitFailure("liftoff", f"mujoco: the stance foot lifted off the ground at t = {pl.d.time:.3f} s")

    def _check_fall(self, toe0, t_step):
        cfg, pl = self.config, self.plant
        hip_z = pl.d.xpos[pl.body["torso"]][2]
        if hip_z < cfg.fall_height_fraction * pl.leg_length:
            raise GaitFailure("fall", f"mujoco: the hips fell to {hip_z:.2f} m at t = {pl.d.time:.3f} s")
        slide = 0.0 if toe0 is None else float(np.linalg.norm(pl.d.xpos[pl.body[f"{self.stance}_foot"]][:2] - toe0[:2]))
        if slide > cfg.slip_m:
            raise GaitFailure("slip", f"mujoco: the stance foot slipped {slide * 1e3:.0f} mm at t = {pl.d.time:.3f} s")
        if t_step > cfg.step_timeout_s:
            raise GaitFailure("no_impact", f"mujoco: no touchdown within {cfg.step_timeout_s:g} s of a step "
                              f"(t = {pl.d.time:.3f} s)")
