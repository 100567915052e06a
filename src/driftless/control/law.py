"""The HZD control law of every walker: u* + PD on the outputs (5)-(6), the switch of h_c at
theta_c, and the event-based law's adjustment of a stride's gait (docs/architecture.md §3).

``HZDLaw`` holds what the controller believes: its model of the robot (its gait surfaces S cap Z,
its u*), the PD gains and, optionally, the event-based stride law. A walker asks it, once per
stride, for the gait the stride runs (``stride_gait``), and once per step, after the impact, for
that step's law (``begin_step``: h_c matched to the post-impact state). A ``StepLaw`` then gives
the law in the form each plant needs:

- ``stepper``: the compiled DOP853 steps of the closed loop, the law and the plant's dynamics
  compiled together: the controller's model (``closed_loop.closed_loop_function``), or a plant of
  the same structure with other numbers, given as an input (``foreign_closed_loop_function``);
- ``control``: u(q, qd) of the compiled closed loop of the controller's model, for a plant whose
  dynamics SciPy integrates (Pinocchio's, of a perturbed robot: the reference of the foreign loop);
- ``evaluate``: (u, y) at a measured state, for a plant measured step by step (MuJoCo);
- ``reference``: the same law in Python (``hzd.IOLinearizingController``), the reference the
  compiled one is tested against.

h_c acts while theta < theta_c (``hc_on``); the integrators split the step at theta_c (h_c is
only C1 there), MuJoCo's loop switches at the first measured theta past it.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from ..model.robot import BipedModel
from .closed_loop import NO_LIMIT, compiled_closed_loop, compiled_foreign_closed_loop
from .codegen import FastCall
from .dop853 import Stepper
from .event_feedback import EventFeedback
from .gait import GaitParams
from .hzd import IOLinearizingController, StepOutputs, theta_of
from .placement import shifted_landings
from .reaction import Reaction
from .surface import Surface, build_surface
from .symbolic import param_vector


class HZDLaw:
    """The controller: its model, PD gains, event-based stride law, and its gaits' surfaces.

    Args:
        model: the robot as the controller knows it (gait surfaces, u*).
        kp, kd: PD gains on the outputs (1/s^2, 1/s); they only guard against integration drift
            and disturbances (kp = kd = 0 is the paper's u*).
        feedback: the event-based stride law (``event_feedback.EventFeedback``), or None: the
            library's open-loop primitives.
        reaction: the reaction within a step to a measured push (``reaction.Reaction``), or None.
    """

    def __init__(self, model: BipedModel, kp: float, kd: float, feedback: EventFeedback | None = None,
                 reaction: Reaction | None = None):
        self.model = model
        self.kp, self.kd = float(kp), float(kd)
        self.feedback, self.reaction = feedback, reaction
        self._surfaces: dict = {}

    def surface(self, gait: GaitParams) -> Surface:
        """The gait's surface S cap Z on the controller's model (built once per gait object).

        Args:
            gait: a primitive.
        Returns:
            Surface.
        """
        key = id(gait)
        if key not in self._surfaces:
            self._surfaces[key] = (gait, build_surface(self.model, gait))
        return self._surfaces[key][1]

    def stride_gait(self, gait: GaitParams, z) -> GaitParams:
        """The gait a stride from the pre-impact state z runs: ``gait`` with the event-based law's
        bumps (the same S cap Z), or ``gait`` itself without a law.

        Args:
            gait: the primitive.
            z: the measured pre-impact (q1', theta') (rad/s).
        Returns:
            GaitParams.
        """
        return gait if self.feedback is None else self.feedback.adjust(gait, z)

    def begin_step(self, gait: GaitParams, outputs_gait: GaitParams, q, qd, sign: float) -> "StepLaw":
        """The law of the step that starts at the post-impact state (q, qd).

        Args:
            gait: the primitive (its surface S cap Z).
            outputs_gait: the gait whose outputs the step tracks (``stride_gait``'s).
            q, qd: the post-impact state, the step's model coordinates.
            sign: +1 for the left step (+beta), -1 for the right step (mirrored coordinates).
        Returns:
            StepLaw.
        """
        surf = self.surface(gait)
        return StepLaw(self, surf, StepOutputs.after_impact(outputs_gait, surf, q, qd, sign), gait)


@dataclass
class StepLaw:
    """The law of one step (h_d, h_s with the step's sign, h_c matched after its impact) of the
    primitive ``gait``."""

    law: HZDLaw
    surface: Surface
    outputs: StepOutputs
    gait: GaitParams

    @property
    def theta_c(self) -> float:
        """Where h_c ends (rad)."""
        return self.outputs.theta_c

    def react(self, q: np.ndarray, qd_before: np.ndarray, qd_after: np.ndarray, forecast=None) -> "StepLaw | None":
        """The law of the rest of the step if the measured jump (q, qd_before) -> (q, qd_after)
        is a push the law reacts to (``reaction.Reaction.react``), else None. Of the re-targeted
        paths (h_c ending at ``[recovery] corr_frac``, then at each of ``alternatives``; then the
        same landing at each shift of ``landing_dx_m`` x ``landing_dy_m``, ``_landed``; last, this
        law as it is, its PD terms chasing the jump), the one ``_pick`` takes by the walker's
        prediction; the first without ``forecast``.

        Args:
            q: the configuration; qd_before, qd_after: the measured velocities around the jump.
            forecast: (StepLaw, q, qd) -> Forecast, the walker's prediction on the controller's
                model of this step and the ``[recovery] forecast_steps`` - 1 after it
                (``walk.model_walker.ModelWalker.forecast``), or
                None.
        Returns:
            StepLaw (same surface, re-targeted outputs, or this law), or None.
        """
        if self.law.reaction is None:
            return None
        outs = self.law.reaction.react(self.outputs, q, qd_before, qd_after,
                                       (self.surface.theta_plus, self.surface.theta_minus))
        if outs is None:
            return None
        laws = [dataclasses.replace(self, outputs=o) for o in outs]
        if forecast is None:
            return laws[0]
        c = self.law.reaction.config
        return _pick(itertools.chain(laws, self._landed(q, qd_after), [self]), q, qd_after, forecast,
                     c.min_thetadot_rad_s, c.prefer_thetadot_rad_s, c.max_tracking_error_rad)

    def steadied(self, q: np.ndarray, qd: np.ndarray, forecast) -> "StepLaw":
        """This step's law, or, where ``forecast`` predicts that it falls from the post-impact
        state (q, qd) in this step or the ``forecast_steps`` - 1 after it or keeps less than
        ``[recovery] prefer_thetadot_rad_s`` of theta' (a stall margin) or leaves its outputs more
        than ``max_tracking_error_rad`` from the path, the step re-targeted from
        there with each of ``alternatives``, and then landing at each shift (``_landed``), as
        ``_pick`` takes them (the reaction's pick at the impacts after a push, ``impact_steps``).
        This law itself when there is no reaction.

        Args:
            q, qd: the post-impact state (model coordinates).
            forecast: as for ``react``.
        Returns:
            StepLaw.
        """
        r = self.law.reaction
        if r is None:
            return self
        return _pick(itertools.chain([self], self.lengthened(q, qd), self._landed(q, qd)), q, qd, forecast,
                     r.config.min_thetadot_rad_s, r.config.prefer_thetadot_rad_s, r.config.max_tracking_error_rad)

    def lengthened(self, q: np.ndarray, qd: np.ndarray):
        """The step re-targeted from the post-impact state (q, qd) with each of the reaction's
        ``alternatives`` h_c lengths (the impact steadying's first candidates after the step's own
        law; none without a reaction): a generator.

        Args:
            q, qd: the post-impact state (model coordinates).
        Yields:
            StepLaw.
        """
        r = self.law.reaction
        for c in (() if r is None else r.config.alternatives):
            yield dataclasses.replace(self, outputs=self.outputs.retargeted(q, qd, c))

    def _landed(self, q: np.ndarray, qd: np.ndarray):
        """The rest of the step from (q, qd) re-targeted to land at each of the reaction's
        shifts (``reaction.Reaction.shifts``, nearest first; ``placement.shifted_landings``), with
        each of its h_c lengths: a generator, so the walker's pick builds only the laws it tries.

        Args:
            q, qd: the measured state (model coordinates; theta inside the step, theta' > 0).
        Yields:
            StepLaw.
        """
        r, o, surf = self.law.reaction, self.outputs, self.surface
        earliest = max(theta_of(q), surf.theta_plus + r.min_progress * (surf.theta_minus - surf.theta_plus))
        for land in shifted_landings(self.law.model, o.gait.alpha[:, -1], o.theta_minus, r.shifts, earliest):
            for c in r.lengths:
                yield dataclasses.replace(self, outputs=o.retargeted(q, qd, c, land))

    @property
    def places_feet(self) -> bool:
        """Whether the law has a foot-placement law (``[recovery] placement``)."""
        return self.law.reaction is not None and self.law.reaction.placement is not None

    def placed(self, q: np.ndarray, qd: np.ndarray, unpushed, pushed) -> "StepLaw | None":
        """The law of the rest of the step from the measured state (q, qd), landing where the
        H-LIP law puts the swing foot (``placement.Placement.landing``), or None (no change).

        Args:
            q, qd: the measured state (model coordinates).
            unpushed, pushed: the controller's predictions (q-, qd-, time to the touchdown s, ...)
                of this step's pre-impact state on the unpushed course and from (q, qd).
        Returns:
            StepLaw (same surface, the rest of the path re-targeted to the landing), or None.
        """
        if not self.places_feet:
            return None
        r, o = self.law.reaction, self.outputs
        land = r.placement.landing(self.law.model, self.surface, o.theta_minus, o.gait.alpha[:, -1], unpushed, pushed,
                                   theta_of(q))
        # h_c keeps the length it has: the reaction's pick, or the gait's own after an impact
        return None if land is None else dataclasses.replace(self, outputs=o.retargeted(q, qd, o.gait.corr_frac, land))

    def hc_on(self, theta: float) -> float:
        """1.0 while h_c acts (theta < theta_c), else 0.0."""
        return 1.0 if theta < self.outputs.theta_c else 0.0

    def _compiled(self) -> dict:
        return compiled_closed_loop(self.law.model, self.outputs.gait.degree)

    def stepper(self, hc_on: float, friction: float, rtol: float, atol: float, plant=None,
                max_cop: float = NO_LIMIT, max_torque: float = NO_LIMIT) -> Stepper:
        """Compiled DOP853 steps of the closed loop.

        Args:
            hc_on: 1.0 on [theta+, theta_c], 0.0 after.
            friction: mu_s of the friction event; rtol, atol: the tolerances.
            plant: the RobotParams of a plant that is not the controller's model (None: it is).
            max_cop: the foot: u3 is clipped to |u3| <= max_cop F_z (m; ``closed_loop.foot_limited``).
            max_torque: the motors: every torque is held within +-max_torque (N m;
                ``closed_loop.motor_limited``), before u3's clip.
        Returns:
            Stepper.
        """
        limits = (np.array([min(float(max_cop), NO_LIMIT)]), np.array([min(float(max_torque), NO_LIMIT)]))
        if plant is None:
            return Stepper(self._compiled(), self.outputs.path_params(), hc_on, self.law.kp, self.law.kd, friction,
                           rtol, atol, limits)
        fns = compiled_foreign_closed_loop(self.law.model, self.outputs.gait.degree)
        return Stepper(fns, self.outputs.path_params(), hc_on, self.law.kp, self.law.kd, friction, rtol, atol,
                       (param_vector(plant), *limits))

    def control(self, hc_on: float):
        """u(q, qd, M, h) of the controller's compiled closed loop, whatever the plant's M, h (the
        torques unclipped: the plant's dynamics clip them, ``model.simulate.pinocchio_dynamics``).

        Args:
            hc_on: as ``stepper``.
        Returns:
            The control law, ``model.simulate.Control``.
        """
        f = FastCall(self._compiled()["closed_loop"])
        f(np.zeros(18), self.outputs.path_params(), hc_on, self.law.kp, self.law.kd, NO_LIMIT, NO_LIMIT)

        def control(q, qd, M, h):
            return f(np.concatenate([q, qd]))[2].copy()
        return control

    def evaluator(self):
        """(u, y) = f(q, qd) at measured states, h_c switched at the first theta past theta_c (the
        torques unclipped: the plant clips them, u3 with its measured force).

        Returns:
            A function (q, qd, theta) -> (u (7,), y (7,)), the buffers of one compiled call (copy
            to keep them).
        """
        f = FastCall(self._compiled()["closed_loop"])
        P, kp, kd = self.outputs.path_params(), self.law.kp, self.law.kd
        state = {"hc": 1.0}
        f(np.zeros(18), P, 1.0, kp, kd, NO_LIMIT, NO_LIMIT)

        def evaluate(q, qd, theta):
            if state["hc"] and theta >= self.outputs.theta_c:
                state["hc"] = 0.0
                f(np.zeros(18), P, 0.0, kp, kd, NO_LIMIT, NO_LIMIT)
            res = f(np.concatenate([q, qd]))
            return res[2], res[3]
        return evaluate

    def reference(self) -> IOLinearizingController:
        """The same law in Python with Pinocchio's M, h (the reference of the compiled one)."""
        return IOLinearizingController(self.outputs, self.law.kp, self.law.kd)


@dataclass(frozen=True)
class Forecast:
    """The walker's prediction of a path on the controller's model (the input of ``_pick``).

    least: the least theta' over the rest of this step and the whole next one (rad/s; how far the
        walk stays from stalling), or None where any of the ``[recovery] forecast_steps`` steps
        forecast falls or a touchdown between them has its impulse outside the friction cone.
    lands: whether the rest of this step reaches its touchdown with the impulse in the cone (a
        path that falls only in a later step leaves the impact's steadying a chance).
    lasted_s: how long they last before the fall (s; inf where all stand).
    error: the largest |y| over the rest of this step and the whole next one (rad; how far the
        model's own outputs leave their path, where the foot's clip of u3 or the PD terms' chase
        keep u* from holding them; inf where any step falls).
    """

    least: float | None
    lands: bool
    lasted_s: float
    error: float = np.inf


def _pick(laws, q, qd, forecast, least: float, prefer: float | None = None, max_error: float = np.inf) -> StepLaw:
    """Of ``laws`` (an iterable, built lazily and tried in order), the best by the walker's
    ``forecast`` from (q, qd) (the first of equals). Of the paths that stand, those that keep
    theta' at least ``least`` (rad/s) come first; among them, those tracked (their outputs within
    ``max_error`` of their path, rad: the model's prediction of a path it does not hold is the
    one a plant that is not the model leaves) before the rest; among each, those that keep
    ``prefer`` (rad/s; None: ``least``) before those that keep only ``least``. Where none keeps
    ``least``, the one that stands with the most theta'; where none stands, the first that lands;
    where none lands, the one whose fall comes last. The search stops at the first path that is
    tracked and keeps ``prefer``: the paths after it are never built."""
    prefer = least if prefer is None else max(prefer, least)
    laws = iter(laws)
    first = next(laws)
    top, best, most, lander, latest, longest = None, None, -np.inf, None, first, -np.inf
    for law in itertools.chain([first], laws):
        f = forecast(law, q, qd)
        if f.least is not None:
            key = (f.least >= least, f.error <= max_error, f.least >= prefer)
            if key == (True, True, True):
                return law
            if key[0] and (top is None or key > top[0]):
                top = (key, law)
            if f.least > most:
                best, most = law, f.least
        elif f.lands and lander is None:
            lander = law
        if not f.lands and f.lasted_s > longest:
            latest, longest = law, f.lasted_s
    return top[1] if top is not None else best if best is not None else lander if lander is not None else latest
