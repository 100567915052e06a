"""The MuJoCo walker: the HZD law on an independent physics engine (docs/mujoco.md).

The plant is MuJoCo's (``mujoco_plant.MujocoBiped``); only the controller uses our model. At every
simulation step the walker:

1. reads the stance-pinned model coordinates (q, qd) of (1) from MuJoCo's state;
2. evaluates the step's law (``control.law.StepLaw.evaluator``: u* plus PD of the controller's
   compiled closed loop, h_c switched at theta_c) and applies it to the motors; the stance
   ankle-roll torque u3 is saturated so the centre of pressure stays on the plate
   (``[mujoco] cop_margin``) and every torque within the motors' limit (``[execute] max_torque_nm``,
   at most the MJCF motors' own 150 N m); the swing foot's three joints are held level by PD
   (``[mujoco] foot_hold_*``), the stance foot's yaw and pitch get no torque;
3. switches stance when the swing plate's contact normal force exceeds ``[mujoco] touchdown_n``
   after the step's least progress in theta: the law of the next step (h_c) is built from our
   rigid impact map applied to the measured pre-impact state.

A push is a force on the pelvis over ``[mujoco] push_steps`` simulation steps, applied when the
measured theta first reaches the push's phase; MuJoCo's own dynamics (contact included) take it.
The walker measures the state before the force and after it, and the law's reaction (``[recovery]``,
``control.reaction``) re-targets the rest of the step from the measured state; a push within
``[mujoco] react_after_s`` of the touchdown is reacted to only then, from the state measured there:
the stance plate bounces after a touchdown (its load falls below a tenth of the weight from about
10 to 23 ms after it and lands again at about 25 ms), which the controller's model, pinned at its
toe, does not describe. From the reaction to the pushed step's touchdown, every torque but the
ankle roll's is scaled by the stance plate's load F / ``[mujoco] push_load_gate_n`` where F is less:
a push's force can unload the plate, which cannot pull, and the law's torques, computed for a toe
the ground holds, would then spin the stance leg. With ``[recovery] step_back`` on, where the
controller's model then predicts the step to fall or nearly stall, the walker takes a step back:
its catch and double support run in Python over MuJoCo's steps (``mujoco_step_back``), its re-step
in the C loop (the load gate still on there).

Falls: hips below ``fall_height_fraction`` of the leg, a stance plate that slides more than
``slip_m`` from where it rests once the impact has settled (``impact_settle_s``), a stance plate
that carries no load for ``lift_s``, a step that does not end within ``step_timeout_s``, or a
simulation that becomes unstable.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np

from ..control.gait import GaitParams
from ..control.law import HZDLaw, StepLaw
from ..errors import GaitFailure
from ..model.impact import impact
from ..model.mjcf import PLATE_HALF_M
from ..model.mirror import S_MIRROR
from ..model.params import RobotParams
from ..model.robot import BipedModel
from ..model.simulate import StepRecord
from .course import after_push, at_touchdown
from .model_walker import initial_state, predictor
from .mujoco_loop import Event, Samples, as_array, compiled_loop
from .mujoco_plant import MujocoBiped
from .mujoco_step_back import run_catch_mujoco
from .outcome import Frame, PushRecord, StrideOutcome, WalkState
from .push import Push
from .settings import ExecConfig, MujocoConfig
from .step_back import NEAR_STALL, plan_if_found, restep_law, step_back_reason
from .walker import OwnState

BUDGET_ALL = 1 << 30  # steps a call of the C loop may take: unbounded (it returns at every event anyway)


@dataclass
class _StepRun:
    """What one step records: the samples the C loop wrote (t, q, qd, u, grf, y), its largest |y|,
    the qd measured ``impact_settle_s`` into the step, and a push's bookkeeping."""

    samples: dict = field(default_factory=dict)
    ymax: float = 0.0
    settled: np.ndarray | None = None
    push: PushRecord | None = None

    def step_record(self, frame: Frame, t0, t_end, q_end, qd_end, imp) -> StepRecord:
        """The step's record: sample times from the step's start t0, the ground force in the
        step's frame."""
        s = self.samples
        grf = s["grf"] @ S_MIRROR.T if frame.mirrored else s["grf"]
        return StepRecord(s["t"][:, 0] - t0, s["q"], s["qd"], s["u"], grf, float(t_end), q_end, qd_end, True, imp,
                          s["y"])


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
        # the prediction's foot is the one this loop clips u3 to (cop_margin of the plate)
        self._predictor = (predictor(law, loop.friction, loop.min_touchdown_progress, self.foot_cop_m(config),
                                     loop.max_torque_nm) if law.reaction is not None else None)
        self._course, self._steady = None, 0
        self.kin = law.model if plant_params == law.model.params else BipedModel(plant_params)
        self.plant = MujocoBiped(plant_params)
        self._loop = self.plant.loop()
        c = config
        L = self._loop
        L.touchdown_n, L.cop_margin, L.foot_hold_kp = c.touchdown_n, c.cop_margin, c.foot_hold_kp
        L.max_torque, L.load_gate = loop.max_torque_nm, c.push_load_gate_n
        L.fall_height, L.slip_m, L.lift_s, L.step_timeout_s = c.fall_height_fraction, c.slip_m, c.lift_s, c.step_timeout_s
        L.sample_every = c.sample_every
        longest = c.step_timeout_s  # a step's samples: its timeout; with a step back, the catch and the re-step's too
        if law.reaction is not None and law.reaction.config.step_back:
            longest = 2 * c.step_timeout_s + sum(hi for _, hi in self._predictor.step_back_config.durations)
        self._samples = Samples(L, int(longest / self.plant.m.opt.timestep) // c.sample_every + 1)

    @staticmethod
    def foot_cop_m(config: MujocoConfig) -> float:
        """The largest lateral centre of pressure the loop lets u3 ask of the stance plate (m):
        ``cop_margin`` of its half-width (the loop's clip, ``mujoco_loop``).

        Args:
            config: the ``MujocoConfig``.
        Returns:
            float.
        """
        return config.cop_margin * PLATE_HALF_M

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
        self._loop.forces_known = 0
        self._com_start, self._course, self._steady = st.frame.point(self.kin.com(st.q)), None, 0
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
            if self._steady > 0:  # an impact after a push (``StepLaw.steadied``)
                step, self._steady = step.steadied(self.q, self.qd, self._predictor.forecast), self._steady - 1
            step, self._course = at_touchdown(self._course, step, gait, run, self.q, self.qd, sign,
                                              self._predictor.finish_step if self._predictor else None)
            pre_frame = self.frame
            q_pre, qd_pre, rec = self._step(step, push if push is not None and push.step == k else None)
            if k == 0 and rec.settled is not None:
                impact_error = float(np.max(np.abs(rec.settled - predicted)))
            imp = impact(self.law.model, q_pre, qd_pre)  # the controller's prediction: the next step's h_c
            records.append((pre_frame, rec.step_record(pre_frame, t0, float(self.plant.d.time) - t0, q_pre, qd_pre,
                                                       imp)))
            ymax, pushed = max(ymax, rec.ymax), pushed or rec.push
            if rec.push is not None and self._predictor is not None:
                self._steady = self.law.reaction.config.impact_steps
            self.frame = Frame(pre_frame.point(imp.swing_toe), not pre_frame.mirrored)
            self.q, self.qd = imp.q, imp.qd
        end = WalkState(q_pre, qd_pre, pre_frame)
        self._com_start = pre_frame.point(kin.com(q_pre))
        self._state = end
        return StrideOutcome(end, end.z, com_start, self._com_start, heading_start,
                             pre_frame.yaw(kin.heading(q_pre)), float(self.plant.d.time) - t0, ymax, records, kin,
                             pushed, impact_error)

    def _step(self, step: StepLaw, push: Push | None):
        """One step from the current post-impact state until touchdown, in the C loop
        (``mujoco_loop``, which writes the samples); Python applies a push's force and answers
        the loop's events.

        Returns:
            (q, qd) pre-impact, in the step's coordinates, and the step's ``_StepRun``.
        """
        cfg, pl, L = self.config, self.plant, self._loop
        dt = pl.m.opt.timestep
        walk = self._begin(step, push)
        start = (step, self.q, self.qd)  # the step's own law and post-impact state: a step back's target
        rec, window, budget, pending = _StepRun(), None, BUDGET_ALL, False
        ptrs = (pl.m._address, pl.d._address)
        while True:
            event = walk(*ptrs, ctypes.byref(L), budget)
            if event == Event.TOUCHDOWN:
                if window is not None:
                    rec.push = window.finish(pl)
                rec.ymax, rec.samples = L.ymax, self._samples.taken()
                rec.settled = as_array(L.qd_settled).copy() if L.settled else None
                return as_array(L.q).copy(), as_array(L.qd).copy(), rec
            if event == Event.PUSH:
                before = pl.model_state(self.stance, cfg.fd_step)
                window, budget = _PushWindow(push, cfg.push_steps, dt, pl), 1
                continue
            if event == Event.BUDGET:
                if window is not None:
                    rec.push = window.after_step(pl)
                    window, budget = (None, BUDGET_ALL) if rec.push is not None else (window, 1)
                    if rec.push is not None:
                        now = pl.model_state(self.stance, cfg.fd_step)
                        jump = now[1] - before[1]
                        wait = int(round(cfg.react_after_s / dt)) - L.n  # still in the touchdown's bounce
                        if wait > 0:
                            pending, budget = True, wait
                        else:
                            step = self._react(start, step, now, jump)
                elif pending:
                    pending, budget = False, BUDGET_ALL
                    step = self._react(start, step, pl.model_state(self.stance, cfg.fd_step), jump)
                continue
            raise self._failure(event)

    def _react(self, start, step: StepLaw, state, jump: np.ndarray) -> StepLaw:
        """After a push's force: the law's reaction (``StepLaw.react``) to ``jump``, the change of
        the measured qd across the force, from ``state`` = (q, qd), measured now, and that state
        less the jump (the same as the state before the force where the law reacts at once;
        ``react_after_s`` later, the walk now as it would be unpushed, to first order), landing
        where the foot placement puts it (``walk.course.after_push``, predicted on the controller's
        model), loaded into the C loop; the step's law as it was when the law does not react. Where
        the controller's model then predicts that the step falls, or nearly stalls, a step back
        (``walk.step_back.step_back_reason``, ``_step_back``) toward ``start`` = (the step's own
        law, its post-impact q, qd). From here to the touchdown the C loop scales the torques by
        the stance plate's load where it carries less than ``[mujoco] push_load_gate_n``."""
        q, qd = state
        self._loop.gate_on = int(self._predictor is not None)  # till the touchdown: torques by the load
        before = qd - jump
        reacted = step.react(q, before, qd, self._predictor.forecast if self._predictor else None)
        if reacted is not None:
            reacted, course = after_push(step, reacted, q, before, qd, self._predictor.finish_step)
            self._course = course or self._course
            step = self._load(reacted)
        why = step_back_reason(self.law, self._predictor.finish_step, step, q, qd) if self._predictor else None
        return self._step_back(start, step, q, qd, why == NEAR_STALL) if why else step

    def _load(self, step: StepLaw) -> StepLaw:
        """Load the rest of a step's law (its path, h_c on until theta_c) into the C loop."""
        L, P = self._loop, step.outputs.path_params()
        L.P[:len(P)] = P
        L.theta_c, L.hc = step.theta_c, 1
        return step

    def _step_back(self, start, step: StepLaw, q, qd, optional: bool) -> StepLaw:
        """Plan a step back from the measured (q, qd) (``ModelWalker.step_back_plan`` on the
        controller's model), run its catch and double support in MuJoCo
        (``mujoco_step_back.run_catch_mujoco``), load the re-step (``walk.step_back.restep_law``,
        h_c matched to the state measured at the release) into the C loop, its timeout counted
        from the release and lengthened by the planned re-step's duration, and walk it until the
        rear plate is off the ground (``_lift_rear_foot``). Where the step back is ``optional`` (a
        near stall) and no plan is found, the step goes on as it was (MuJoCo's state has not moved)."""
        pr, L, pl = self._predictor, self._loop, self.plant
        cfg = pr.step_back_config
        plan = plan_if_found(pr.step_back_plan, start, q, qd, optional)
        if plan is None:
            return step
        q, qd = run_catch_mujoco(pl, L, self._samples, self.law.model, plan, cfg, self.config, pr.max_cop,
                                 pr.max_torque)
        if not L.settled:  # pushed before the impact settled: the re-step's slide counts from here
            foot = pl.d.xpos[pl.body[f"{self.stance}_foot"]]
            L.toe0[0], L.toe0[1], L.settled = float(foot[0]), float(foot[1]), 1
            as_array(L.qd_settled)[:] = np.nan
        L.n, L.unloaded, L.forces_known = L.settle + 1, 0.0, 0
        L.step_timeout_s = self.config.step_timeout_s + plan.durations[2]
        pl.hold_swing_foot(self.stance, self.config.foot_hold_kd)
        restep = self._load(restep_law(self.law, step.surface, step.gait, plan, q, qd, step.outputs.sign, cfg))
        self._lift_rear_foot(restep)
        return restep

    def _lift_rear_foot(self, step: StepLaw):
        """The re-step in the C loop, no touchdown taken, until the rear plate, loaded at the
        release, carries less than ``touchdown_n`` (else its load would count as the touchdown once
        theta passes the least progress)."""
        pl, L = self.plant, self._loop
        walk = compiled_loop(self.law.model, step.outputs.gait.degree)
        earliest, L.earliest = L.earliest, float("inf")
        ptrs = (pl.m._address, pl.d._address)
        while True:
            event = walk(*ptrs, ctypes.byref(L), 1)
            if event != Event.BUDGET:
                raise self._failure(event)
            if L.force[1 - L.stance] < self.config.touchdown_n:
                break
        L.earliest = earliest

    def _begin(self, step: StepLaw, push: Push | None):
        """Set the C loop up for ``step`` (the law's numbers, the touchdown rule, a push's phase);
        returns the loop's function."""
        cfg, pl, L = self.config, self.plant, self._loop
        surf = step.surface
        span = surf.theta_minus - surf.theta_plus
        P = step.outputs.path_params()
        L.stance, L.n, L.hc, L.unloaded, L.settled, L.ymax = int(self.frame.mirrored), 0, 1, 0.0, 0, 0.0
        L.gate_on = 0  # a pushed step's load gate ends with it (``_react`` turns it on)
        L.n_samples = 0
        L.P[:len(P)] = P
        L.kp, L.kd, L.theta_c = self.law.kp, self.law.kd, step.theta_c
        L.earliest = surf.theta_plus + self.min_progress * span
        L.push_at = float("nan") if push is None else surf.theta_plus + push.phase * span
        L.settle = max(1, int(round(cfg.impact_settle_s / pl.m.opt.timestep)))
        L.step_timeout_s = cfg.step_timeout_s  # (a step back's re-step lengthens it)
        pl.hold_swing_foot(self.stance, cfg.foot_hold_kd)
        return compiled_loop(self.law.model, step.outputs.gait.degree)

    def _failure(self, event: int) -> GaitFailure:
        """The fall a loop's event reports."""
        cfg, pl, t = self.config, self.plant, self.plant.d.time
        L = self._loop
        if event == Event.UNSTABLE:
            return GaitFailure("integration", f"mujoco: the simulation became unstable at t = {L.t_before:.3f} s")
        if event == Event.FALL:
            return GaitFailure("fall", f"mujoco: the hips fell to {pl.d.xpos[pl.body['torso']][2]:.2f} m at t = {t:.3f} s")
        if event == Event.SLIP:
            return GaitFailure("slip", f"mujoco: the stance foot slipped {L.slide * 1e3:.0f} mm at t = {t:.3f} s")
        if event == Event.TIMEOUT:
            return GaitFailure("no_impact", f"mujoco: no touchdown within {cfg.step_timeout_s:g} s of a step (t = "
                               f"{t:.3f} s)")
        return GaitFailure("liftoff", f"mujoco: the stance foot lifted off the ground at t = {t:.3f} s")
