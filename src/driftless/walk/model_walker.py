"""The model walker: strides of the 18-dim closed loop (1) under the HZD law, on our own plant
(docs/architecture.md §4, §9).

Independent of the reduced map: Pinocchio dynamics (or their compiled CasADi twin), an adaptive
integrator in time, touchdown found by an event on the swing-toe height, the impact solved in
extended coordinates. The plant is the controller's model or another robot of the same structure
(a plant that is not the model: its dynamics, impacts and kinematics under the controller's u*).
Either way the law and the plant's dynamics are compiled together and integrated by DOP853 with
compiled steps (``control.dop853``; a foreign plant's parameters are an input of the compiled
loop). ``backend="pinocchio"`` is the reference: SciPy's DOP853 on Pinocchio's dynamics, with the
law in Python (nominal plant) or the controller's compiled u* (a foreign plant).

The stance foot is the MJCF's plate: the stance ankle-roll torque u3 is clipped so that the lateral
centre of pressure |u3| / F_z stays within ``max_cop`` under the plant's ground force, as MuJoCo's
walker clips it with the measured force (``control.closed_loop.foot_limited``; the unpushed library
needs at most 0.048 m, so the clip acts only on pushed or perturbed walks). Before that clip every
torque is held within the MJCF motors' limit ``max_torque`` (150 N m; ``closed_loop.motor_limited``;
the library's orbits peak at about 30 N m), as MuJoCo's motors hold them.

A swing-toe touchdown is an impact when theta has covered at least ``min_touchdown_progress`` of
the step's range [theta+, theta-] (earlier: a fall, "clearance"), the toe moves down into the
ground (else a fall, "scuff") and the impulse lies in the friction cone (else "impact_friction");
an early touchdown is a shorter step, and the next step's h_c is matched to the state it leaves.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from ..control.gait import GaitParams
from ..control.hzd import theta_of
from ..control.law import Forecast, HZDLaw, StepLaw
from ..control.step_back import StepBackConfig, StepBackPlan, plan_step_back
from ..control.surface import Surface
from ..errors import GaitFailure
from ..model.chain import THETA_GRAD
from ..model.impact import ImpactResult, impact
from ..model.mirror import S_MIRROR
from ..model.mjcf import PLATE_HALF_M, TORQUE_LIMIT_NM
from ..model.robot import BipedModel
from ..model.simulate import pinocchio_dynamics, simulate_phase
from .course import Course, after_push, at_touchdown
from .outcome import Frame, PushRecord, StrideOutcome, WalkState
from .push import Push
from .step_back import (NEAR_STALL, plan_if_found, restep_floors, restep_law, restep_stands, run_catch,
                        step_back_reason, stretched)
from .walker import OwnState

BACKENDS = ("compiled", "pinocchio")


class StepPrediction(NamedTuple):
    """The controller's prediction of the rest of a step (``ModelWalker.finish_step``): the
    pre-impact state q-, qd- (model coordinates), the time to the touchdown (s), the touchdown's
    ``ImpactResult``, the least theta' on the way (rad/s) and the largest |y| on the way (rad).
    A tuple, so the course and the foot placement read it by position too."""

    q: np.ndarray
    qd: np.ndarray
    time_s: float
    impact: ImpactResult
    least_thetadot: float
    max_error: float


def initial_state(surface: Surface, plant: BipedModel, z, pose=(0.0, 0.0, 0.0)) -> WalkState:
    """The pre-impact state on S cap Z from z such that the next stride starts with its CoM at
    (X, Y) and heading Theta (pose), like a plan's root node.

    Args:
        surface: the first primitive's surface (the controller's).
        plant: the plant's kinematics (its CoM places the frame).
        z: (q1', theta') (rad/s); pose: (X [m], Y [m], Theta [rad]).
    Returns:
        WalkState (right stance: the stride starts with a left step).
    """
    X, Y, Th = pose
    psi = Th - surface.heading_offset
    q = surface.q_minus.copy()
    q[0] = surface.q_plus[0] - psi
    qd = surface.A_minus @ np.asarray(z, float)
    c = plant.com(q)
    p = np.array([X, Y, 0.0]) - S_MIRROR @ np.array([c[0], c[1], 0.0])
    return WalkState(q, qd, Frame(p, True))


def pelvis_velocity_jump(model: BipedModel, q, impulse, frame: Frame) -> np.ndarray:
    """The change of qd (model coordinates of the step's frame) an impulse on the pelvis causes
    on the pinned chain: M(q) dqd = J_pelvis(q)^T P (the stance toe holds; the ground's reaction
    impulse is what the pin needs).

    Args:
        model: the plant; q: its configuration; impulse: P in the world (3,), N s; frame: the
            step's frame (mirrored: world y is model -y).
    Returns:
        (9,) dqd.
    """
    P = S_MIRROR @ impulse if frame.mirrored else np.asarray(impulse, float)
    J = model.frame_jacobian(q, "pelvis")[:3, 3:]
    return np.linalg.solve(model.mass_matrix(q), J.T @ P)


def predictor(law: HZDLaw, friction: float, min_touchdown_progress: float, max_cop: float,
              max_torque: float) -> "ModelWalker":
    """The walker of the controller's predictions: ``law`` on its own model, at the integrator
    tolerance ``[recovery] predict_rtol`` (atol a tenth of it), no samples
    (``ModelWalker.finish_step``).

    Args:
        law: the controller (with its reaction); friction, min_touchdown_progress, max_cop,
            max_torque: as ``ModelWalker``'s.
    Returns:
        ModelWalker.
    """
    rtol = law.reaction.config.predict_rtol
    return ModelWalker(law.model, law, friction, rtol, rtol / 10, 0, "compiled", min_touchdown_progress, max_cop,
                       max_torque)


class ModelWalker(OwnState):
    """Walks primitives on our full-order model (module docstring). Implements ``walk.Walker``.

    Args:
        plant: the robot simulated: its dynamics, impacts and kinematics.
        law: the controller (its model may differ from the plant).
        friction: mu_s; rtol, atol: the integrator's tolerances.
        n_samples: samples recorded per phase (0: the integrator's steps).
        backend: "compiled" or "pinocchio" (module docstring).
        min_touchdown_progress: the least progress in theta for a touchdown to be an impact.
        max_cop: the foot's largest lateral centre of pressure |u3| / F_z (m; module docstring).
        max_torque: the motors' limit on every torque (N m; module docstring).
    """

    supports = frozenset({"push", "set_state"})

    def __init__(self, plant: BipedModel, law: HZDLaw, friction: float = 0.7, rtol: float = 5e-10,
                 atol: float = 5e-11, n_samples: int = 0, backend: str = "compiled",
                 min_touchdown_progress: float = 0.5, max_cop: float = PLATE_HALF_M,
                 max_torque: float = TORQUE_LIMIT_NM):
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.plant, self.law, self.backend = plant, law, backend
        self.friction, self.rtol, self.atol, self.n_samples = friction, rtol, atol, n_samples
        self.min_touchdown_progress, self.max_cop = min_touchdown_progress, float(max_cop)
        self.max_torque = float(max_torque)
        self.foreign = law.model.params != plant.params  # a plant that is not the controller's model
        self._predictor: ModelWalker | None = None
        self._course: Course | None = None
        self._steady = 0

    def reset(self, gait: GaitParams, z, pose=(0.0, 0.0, 0.0)) -> WalkState:
        """Start on S cap Z of ``gait`` at z, placed as a plan's root node (``initial_state``)."""
        self._state, self._course, self._steady = initial_state(self.law.surface(gait), self.plant, z, tuple(pose)), None, 0
        return self._state

    def set_state(self, state: WalkState):
        """Continue from any pre-impact state (the model's own coordinates)."""
        self._state, self._course, self._steady = state, None, 0

    def stride(self, gait: GaitParams, push: Push | None = None) -> StrideOutcome:
        """One stride from the walker's state, which becomes the stride's end state.

        Args:
            gait: the primitive; push: an impulse during the stride, or None.
        Returns:
            StrideOutcome.
        Raises:
            GaitFailure: a fall, named (the state stays where the stride started).
        """
        out, self._course, self._steady = self._stride(gait, self.state, push, self._course, self._steady)
        self._state = out.state
        return out

    def stride_from(self, gait: GaitParams, state: WalkState, push: Push | None = None) -> StrideOutcome:
        """The full-order stride map from ``state``: impact, left step (+beta), impact, right step
        (-beta, mirrored coordinates). Does not change the walker's state.

        Args:
            gait: the primitive; state: the pre-impact state that ends the previous stride;
            push: an impulse during the stride, or None.
        Returns:
            StrideOutcome.
        Raises:
            GaitFailure: a fall, named.
        """
        return self._stride(gait, state, push, None, 0)[0]

    def _stride(self, gait: GaitParams, state: WalkState, push: Push | None, course: Course | None, steady: int):
        """``stride_from``, and, before and after the stride, the unpushed course the foot
        placement steers back to (``walk.course``; None: none kept) and the impacts still to be
        steadied after a push (``control.law.StepLaw.steadied``, ``[recovery] impact_steps``)."""
        run = self.law.stride_gait(gait, state.z)  # same S cap Z: the law moves interior coefficients only
        m = self.plant
        records: list = []
        q, qd, frame = state.q, state.qd, state.frame
        com_start = frame.point(m.com(q))
        t, ymax, heading_start, pushed = 0.0, 0.0, None, None
        for k, sign in enumerate((1.0, -1.0)):
            imp = impact(m, q, qd)
            frame = Frame(frame.point(imp.swing_toe), not frame.mirrored)
            q, qd = imp.q, imp.qd
            if heading_start is None:
                heading_start = frame.yaw(m.heading(q))
            step = self.law.begin_step(gait, run, q, qd, sign)
            if steady > 0:
                step, steady = step.steadied(q, qd, self._forecast), steady - 1
            step, course = at_touchdown(course, step, gait, run, q, qd, sign, self.predict)
            r, y, rec, pushed_course = self._step(step, q, qd, frame, t, records, k,
                                                  push if push is not None and push.step == k else None)
            course = pushed_course or course
            if rec is not None and self.law.reaction is not None:
                steady = self.law.reaction.config.impact_steps
            pushed = pushed or rec
            ymax = max(ymax, y)
            q, qd, t = r.q_end, r.qd_end, r.t_end
        end = WalkState(q, qd, frame)
        return StrideOutcome(end, end.z, com_start, frame.point(m.com(q)), heading_start, frame.yaw(m.heading(q)),
                             t, ymax, records, m, pushed), course, steady

    def _phases(self, step: StepLaw) -> list[dict]:
        """The integrator's closed loop on [theta+, theta_c] and after."""
        if self.backend == "pinocchio" and not self.foreign:
            dyn = pinocchio_dynamics(self.plant, step.reference(), self.max_cop, self.max_torque)
            return [dict(dynamics=dyn), dict(dynamics=dyn)]
        if self.backend == "pinocchio":
            return [dict(dynamics=pinocchio_dynamics(self.plant, step.control(on), self.max_cop, self.max_torque))
                    for on in (1.0, 0.0)]
        plant = self.plant.params if self.foreign else None
        return [dict(dynamics=None, stepper=step.stepper(on, self.friction, self.rtol, self.atol, plant, self.max_cop,
                                                         self.max_torque)) for on in (1.0, 0.0)]

    def _step(self, step: StepLaw, q, qd, frame, t0, records, k, push: Push | None):
        """One step until touchdown: (its last StepRecord, max |y|, the PushRecord or None, the
        unpushed course from the push or None). The state jumps only at a push: the law sees it on
        both sides there, and a law that reacts (``StepLaw.react``) re-targets the rest of the
        step, landing where the foot placement puts it (``walk.course.after_push``)."""
        common = dict(friction=self.friction, rtol=self.rtol, atol=self.atol, n_samples=self.n_samples,
                      step_index=k)
        surf = step.surface
        th0, span = surf.theta_plus, surf.theta_minus - surf.theta_plus
        earliest = th0 + self.min_touchdown_progress * span
        # segments (phase, theta where it stops or None for touchdown, pushed): h_c acts until
        # theta_c; a push splits the segment it falls in
        segments = [(0, step.theta_c, False), (1, None, False)]
        if push is not None:
            th_p = th0 + push.phase * span
            i = 0 if th_p <= step.theta_c else 1
            segments.insert(i, (i, th_p, True))
        phases = self._phases(step)
        start = (step, q, qd)  # the step's own law and post-impact state: the step back's target
        ymax, t, r, rec, course = 0.0, t0, None, None, None
        while segments:
            phase, th_stop, pushed = segments.pop(0)
            if th_stop is None or theta_of(q) < th_stop:  # (a push exactly at theta_c: nothing to integrate)
                stop = None if th_stop is None else (lambda qq, a=th_stop: theta_of(qq) - a)
                r = simulate_phase(self.plant, q, qd, t0=t, stop=stop,
                                   touchdown_ok=lambda qq: theta_of(qq) >= earliest, **common, **phases[phase])
                if r.y is None:  # SciPy's integrator gives no outputs: evaluate them at the samples
                    r = dataclasses.replace(r, y=np.array([step.outputs.output(qq, vv)[0] for qq, vv in zip(r.q, r.qd)]))
                records.append((frame, r))
                ymax = max(ymax, float(np.max(np.abs(r.y))))
                q, qd, t = r.q_end, r.qd_end, r.t_end
                if r.touchdown:
                    break
            if pushed:
                before = qd
                qd, rec = self._push(push, q, qd, frame)
                reacted = step.react(q, before, qd, self._forecast)
                if reacted is not None:
                    step, course = after_push(step, reacted, q, before, qd, self.predict)
                    phases = self._phases(step)
                    segments = [(0, step.theta_c, False), (1, None, False)]
                why = step_back_reason(self.law, self.predict, step, q, qd)
                backed = self._step_back(start, step, q, qd, frame, t, records, why == NEAR_STALL) if why else None
                if backed is not None:
                    step, q, qd, t = backed
                    phases = self._phases(step)
                    segments = [(0, step.theta_c, False), (1, None, False)]
        return r, ymax, rec, course

    @property
    def step_back_config(self) -> StepBackConfig:
        """The step back's settings: the module's defaults, the friction coefficient
        ``[recovery] step_back_mu``."""
        return StepBackConfig(mu=self.law.reaction.config.step_back_mu)

    def step_back_plan(self, start, q, qd, near_stall: bool = False) -> StepBackPlan:
        """A step back from the pushed state (q, qd) to the step's unpushed pre-impact state: the
        controller's prediction of the step's own law from its post-impact state, its samples the
        re-step's initial guess (``control.step_back``). A ``near_stall``'s re-step is planned to
        keep ``[recovery] prefer_thetadot_rad_s`` of theta', and where IPOPT finds no such plan,
        its double support is the longest allowed (``walk.step_back.stretched``) or its re-step
        falls on the controller's model (``walk.step_back.restep_stands``), to keep the step
        back's own least theta' (``walk.step_back.restep_floors``), whose re-step must stand too.

        Args:
            start: (the step's own law, its post-impact q, qd) (model coordinates).
            q, qd: the state the push left.
            near_stall: the step back answers a near stall (``step_back_reason``), not a fall.
        Returns:
            StepBackPlan.
        Raises:
            GaitFailure: kind "step_back": the unpushed step falls on the controller's model, or
                IPOPT finds no plan (a near stall's: none whose re-step stands).
        """
        law0, q0, qd0 = start
        samples: list = []
        try:
            unpushed = self._prediction()._step(law0, q0, qd0, Frame(np.zeros(3), False), 0.0, samples, 0, None)[0]
        except GaitFailure as e:
            raise GaitFailure("step_back", f"no target: the unpushed step falls on the controller's model ({e})") from e
        ts = np.concatenate([rec.t for _, rec in samples])
        keep = np.concatenate([[True], np.diff(ts) > 1e-9])
        guess = (ts[keep], np.vstack([rec.q for _, rec in samples])[keep],
                 np.vstack([rec.qd for _, rec in samples])[keep])
        failed, floors = None, restep_floors(self.step_back_config, self.law.reaction.config, near_stall)
        for k, cfg in enumerate(floors):
            try:
                plan = plan_step_back(self.law.model.params, q, qd, unpushed.q_end, unpushed.qd_end, *guess,
                                      self.max_cop, self.max_torque, cfg)
            except GaitFailure as e:
                failed = e
                continue
            if not near_stall:
                return plan
            if k < len(floors) - 1 and stretched(plan, cfg):
                failed = GaitFailure("step_back", f"the plan keeping {cfg.min_thetadot:g} rad/s needs the longest "
                                     "double support")
                continue
            if restep_stands(self.law, self.predict, start, plan, cfg):
                return plan
            failed = GaitFailure("step_back", f"the re-step planned to keep {cfg.min_thetadot:g} rad/s falls on "
                                 "the controller's model from the plan's own release state")
        raise failed

    def _step_back(self, start, step: StepLaw, q, qd, frame: Frame, t: float, records: list, optional: bool):
        """Plan a step back from (q, qd) (``step_back_plan``), run its catch and double support on
        the plant and return (the re-step's law, the release state, its time) (``walk.step_back``);
        None where it is ``optional`` (a near stall) and no plan is found."""
        cfg = self.step_back_config
        plan = plan_if_found(self.step_back_plan, start, q, qd, optional)
        if plan is None:
            return None
        q, qd, t, record = run_catch(self.plant, self.law.model, plan, q, qd, t, self.friction, self.max_cop,
                                     self.max_torque, cfg)
        records.append((frame, record))
        return restep_law(self.law, step.surface, step.gait, plan, q, qd, step.outputs.sign, cfg), q, qd, t

    def predict(self, step: StepLaw, q, qd):
        """The controller's prediction of a step's pre-impact state (foot placement,
        ``walk.course``): the rest of the step from (q, qd), unpushed, on the controller's model
        (``predictor``'s ``finish_step``).

        Args:
            step: the step's law; q, qd: the state (model coordinates).
        Returns:
            StepPrediction, or None: the model says the step falls.
        """
        return self._prediction().finish_step(step, q, qd)

    def _forecast(self, step: StepLaw, q, qd) -> Forecast:
        return self._prediction().forecast(step, q, qd)

    def _prediction(self) -> "ModelWalker":
        if self._predictor is None:
            self._predictor = predictor(self.law, self.friction, self.min_touchdown_progress, self.max_cop,
                                        self.max_torque)
        return self._predictor

    def forecast(self, step: StepLaw, q, qd) -> Forecast:
        """How well, on this walker's plant, the rest of the step from (q, qd) and the
        ``[recovery] forecast_steps`` - 1 whole steps after it stand (the reaction's pick of its
        path, ``control.law.StepLaw.react``): the least theta' over the rest of this step and the
        next (rad/s; how far the walk stays from stalling), None where any of them falls or a
        touchdown between them has its impulse outside the friction cone; whether the rest of this
        step reaches its touchdown; how long they last before a fall; the largest |y| over the
        rest of this step and the next (rad; how well the model holds the path). Each step after this one is
        the one the walker's impact steadying would take: the gait's own, or where that falls the
        first of its re-targeted h_c lengths that stands (``StepLaw.lengthened``).

        Args:
            step: the step's law; q, qd: the state (model coordinates).
        Returns:
            Forecast.
        """
        try:
            end = self._rest(step, q, qd)
        except GaitFailure as e:
            return Forecast(None, False, float(e.at or 0.0))
        least, error, lasted, imp, sign = end.least_thetadot, end.max_error, end.time_s, end.impact, step.outputs.sign
        for k in range(self.law.reaction.config.forecast_steps - 1):
            sign = -sign
            nxt = self.law.begin_step(step.gait, step.gait, imp.q, imp.qd, sign)
            try:
                after = self._rest(nxt, imp.q, imp.qd)
            except GaitFailure as e:
                fell_at = lasted + float(e.at or 0.0)
                after = next(filter(None, (self.finish_step(s, imp.q, imp.qd) for s in nxt.lengthened(imp.q, imp.qd))),
                             None)
                if after is None:
                    return Forecast(None, True, fell_at)
            if k == 0:  # the margins are judged on this step and the next; later ones need only stand
                least, error = min(least, after.least_thetadot), max(error, after.max_error)
            lasted, imp = lasted + after.time_s, after.impact
        return Forecast(least, True, np.inf, error)

    def finish_step(self, step: StepLaw, q, qd):
        """The rest of a step from (q, qd) on this walker's plant, unpushed.

        Args:
            step: the step's law; q, qd: the state (model coordinates).
        Returns:
            StepPrediction, or None: the step falls.
        """
        try:
            return self._rest(step, q, qd)
        except GaitFailure:
            return None

    def _rest(self, step: StepLaw, q, qd):
        """``finish_step``'s prediction, the fall raised (``GaitFailure``, its time from (q, qd))."""
        records: list = []
        r, ymax = self._step(step, q, qd, Frame(np.zeros(3), False), 0.0, records, 0, None)[:2]
        least = min(float(np.min(rec.qd @ THETA_GRAD)) for _, rec in records)
        return StepPrediction(r.q_end, r.qd_end, r.t_end, r.impact, least, ymax)

    def _push(self, push: Push, q, qd, frame: Frame):
        """qd after an impulse on the pelvis (``pelvis_velocity_jump``), and its record: the pin's
        reaction L from the extended dynamics, M_e [0; dqd] = J_e^T P + [L; 0]."""
        m = self.plant
        dqd = pelvis_velocity_jump(m, q, push.vector, frame)
        after = qd + dqd
        P = frame.vector(push.vector)
        Me, _ = m.extended_terms(q, np.zeros(9))
        Je = m.frame_jacobian(q, "pelvis")[:3]
        reaction = (Me @ np.concatenate([np.zeros(3), dqd]) - Je.T @ P)[:3]
        rec = PushRecord(push, push.vector, frame.vector(m.com_velocity(q, qd)), frame.vector(m.com_velocity(q, after)),
                         frame.vector(reaction), 0.0)
        return after, rec
