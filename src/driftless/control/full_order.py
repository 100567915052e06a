"""The full-order stride map: the 18-dim closed loop (1) under u*_p with event-detected impacts.

Independent of the reduced map: Pinocchio dynamics, an adaptive integrator in time, touchdown found
by an event on the swing-toe height, the impact solved in extended coordinates. World bookkeeping
follows docs/architecture.md §2: each step's model frame sits at its stance toe; right steps are mirrored, so a
model point x is the world point p + S x. The stride's outputs (dq1, dX, dY) are measured in the
world, which makes this the check on the reduced map's bookkeeping (tests: full vs reduced).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigError
from ..model.chain import THETA_GRAD
from ..model.impact import impact
from ..model.mirror import S_MIRROR
from ..model.robot import BipedModel
from ..model.simulate import pinocchio_dynamics, simulate_phase
from .gait import GaitParams
from .hzd import IOLinearizingController, StepOutputs, theta_of
from .surface import Surface, build_surface, to_heading_frame

if TYPE_CHECKING:
    from ..config import ExecConfig
    from .event_feedback import EventFeedback


@dataclass(frozen=True)
class Frame:
    """A step's model frame in the world: origin at the stance toe, mirrored for right stance."""

    p: np.ndarray
    mirrored: bool

    def point(self, x: np.ndarray) -> np.ndarray:
        return self.p + (S_MIRROR @ x if self.mirrored else x)

    def yaw(self, model_yaw: float) -> float:
        return -model_yaw if self.mirrored else model_yaw


@dataclass
class WalkState:
    """Pre-impact state of the full model and its frame (the state between two strides)."""

    q: np.ndarray
    qd: np.ndarray
    frame: Frame

    @property
    def z(self) -> np.ndarray:
        return np.array([self.qd[0], float(THETA_GRAD @ self.qd)])


@dataclass
class StrideOutcome:
    state: WalkState  # pre-impact state at the end of the stride
    z_next: np.ndarray
    com_start: np.ndarray  # world CoM at the stride's start (impact)
    com_end: np.ndarray
    heading_start: float
    heading_end: float
    duration: float
    max_abs_y: float  # largest |y| along the stride (hybrid invariance)
    records: list = field(default_factory=list)  # (Frame, StepRecord) per phase

    @property
    def dq1(self) -> float:
        """Heading change over the stride, wrapped to (-pi, pi]."""
        d = self.heading_end - self.heading_start
        return float(d - 2 * np.pi * np.ceil((d - np.pi) / (2 * np.pi)))

    @property
    def dXY(self) -> np.ndarray:
        """CoM displacement over the stride in the heading frame at its start (m)."""
        return to_heading_frame(self.com_end - self.com_start, self.heading_start)

    def com_path(self, model: BipedModel) -> np.ndarray:
        """World CoM at every recorded sample of the stride.

        Args:
            model: the robot the stride was simulated with.
        Returns:
            (n, 3) positions (m), in time order.
        """
        pts = [frame.point(model.com(q)) for frame, rec in self.records for q in rec.q]
        return np.array(pts).reshape(-1, 3)


@dataclass(frozen=True)
class Push:
    """A horizontal impulse on the pelvis, applied as an instantaneous velocity jump through the
    pinned mass matrix (the stance toe holds; the ground's reaction impulse is what the pin needs):
    qd+ = qd- + M(q)^-1 J_pelvis(q)^T P.

    step: the stride's step it acts in (0: the first, 1: the second); phase: where, as a fraction
    of the step's theta range [theta+, theta-], in [0, 1); impulse: (P_x, P_y) in the world (N s).
    """

    step: int
    phase: float
    impulse: tuple[float, float]

    def velocity_jump(self, model: BipedModel, q: np.ndarray, frame: "Frame") -> np.ndarray:
        """The change of qd (model coordinates of the step's frame) the impulse causes."""
        P = np.array([self.impulse[0], self.impulse[1], 0.0])
        if frame.mirrored:
            P = S_MIRROR @ P
        J = model.frame_jacobian(q, "pelvis")[:3, 3:]
        return np.linalg.solve(model.mass_matrix(q), J.T @ P)


class FullOrderModel:
    """Closed-loop full-order simulation of strides for a set of gait primitives.

    A swing-toe touchdown is an impact when theta has covered at least ``min_touchdown_progress``
    of the step's range [theta+, theta-] (earlier: a fall, "clearance"), the toe moves down into
    the ground (else a fall, "scuff") and the impulse lies in the friction cone (else
    "impact_friction"); an early touchdown is a shorter step, and the next step's h_c is matched to
    the state it leaves.
    """

    def __init__(self, model: BipedModel, kp: float = 100.0, kd: float = 20.0, friction: float = 0.7,
                 rtol: float = 5e-10, atol: float = 5e-11, n_samples: int = 0, backend: str = "compiled",
                 min_touchdown_progress: float = 0.5, controller: BipedModel | None = None,
                 feedback: "EventFeedback | None" = None):
        """Args:
            model: the robot simulated (the plant): its dynamics, impacts and kinematics.
            kp, kd: PD gains on the outputs; friction: mu_s; rtol, atol: tolerances.
            n_samples: samples recorded per phase (0: the integrator's steps).
            backend: "compiled" (the compiled closed loop and DOP853 steps) or "pinocchio" (SciPy's
                DOP853 on Pinocchio's dynamics, the reference).
            min_touchdown_progress: see the class.
            controller: the model the controller believes in (its gait surfaces and u*), when it
                is not the plant; the plant then runs on Pinocchio's dynamics under the compiled
                u* of ``controller``.
            feedback: an event-based stride law (``control.event_feedback``): each stride runs its
                primitive with the bumps the law gives for the measured pre-impact z; None: the
                open-loop primitives.
        """
        if backend not in ("compiled", "pinocchio"):
            raise ValueError("backend must be 'compiled' or 'pinocchio'")
        self.backend = backend
        self.model = model
        self.controller = controller if controller is not None and controller.params != model.params else None
        self.kp, self.kd, self.friction = kp, kd, friction
        self.rtol, self.atol, self.n_samples = rtol, atol, n_samples
        self.min_touchdown_progress = min_touchdown_progress
        self.feedback = feedback
        self._surfaces: dict = {}

    @classmethod
    def from_config(cls, model: BipedModel, config: "ExecConfig", n_samples: int | None = None,
                    controller: BipedModel | None = None, feedback: "EventFeedback | None" = None) -> "FullOrderModel":
        """The closed loop with the gains, tolerances and friction of an execution config.

        Args:
            model: the robot (the plant).
            config: an ``ExecConfig`` (kp, kd, rtol, atol, friction, samples_per_phase,
                min_touchdown_progress).
            n_samples: samples recorded per phase (default: config.samples_per_phase).
            controller: the controller's model when it is not the plant (default: the plant).
            feedback: the event-based stride law, used when ``config.event_feedback`` is on.
        Returns:
            FullOrderModel.
        Raises:
            ConfigError: ``config.event_feedback`` is on and no law is given.
        """
        n = config.samples_per_phase if n_samples is None else n_samples
        if config.event_feedback and feedback is None:
            raise ConfigError("[execute] event_feedback is on but no feedback law was designed", "event_feedback")
        return cls(model, config.kp, config.kd, config.friction, config.rtol, config.atol, n,
                   min_touchdown_progress=config.min_touchdown_progress, controller=controller,
                   feedback=feedback if config.event_feedback else None)

    def surface(self, gait: GaitParams) -> Surface:
        """The gait's surface S cap Z, as the controller knows it."""
        key = id(gait)
        if key not in self._surfaces:
            self._surfaces[key] = (gait, build_surface(self.controller or self.model, gait))
        return self._surfaces[key][1]

    def initial_state(self, gait: GaitParams, z: np.ndarray, pose=(0.0, 0.0, 0.0)) -> WalkState:
        """Pre-impact state on S cap Z from z such that the next stride starts with its CoM at
        (X, Y) and heading Theta (pose), like a plan's root node."""
        surf = self.surface(gait)
        X, Y, Th = pose
        psi = Th - surf.heading_offset
        q = surf.q_minus.copy()
        q[0] = surf.q_plus[0] - psi
        qd = surf.A_minus @ np.asarray(z, float)
        c = self.model.com(q)
        p = np.array([X, Y, 0.0]) - S_MIRROR @ np.array([c[0], c[1], 0.0])
        return WalkState(q, qd, Frame(p, True))

    def _step(self, gait, surf, q, qd, frame, sign, t0, records, k, push: Push | None = None):
        out = StepOutputs.after_impact(gait, surf, q, qd, sign)
        common = dict(friction=self.friction, rtol=self.rtol, atol=self.atol, n_samples=self.n_samples,
                      step_index=k)
        if self.backend == "pinocchio":
            dyn = pinocchio_dynamics(self.model, IOLinearizingController(out, self.kp, self.kd))
            phases = [dict(dynamics=dyn), dict(dynamics=dyn)]
        elif self.controller is not None:
            phases = [dict(dynamics=pinocchio_dynamics(self.model, self._nominal_control(gait, out, on)))
                      for on in (1.0, 0.0)]
        else:
            from .closed_loop import compiled_closed_loop
            from .dop853 import Stepper
            fns = compiled_closed_loop(self.model, gait.degree)
            P = out.path_params()
            phases = [dict(dynamics=None, stepper=Stepper(fns, P, on, self.kp, self.kd, self.friction, self.rtol,
                                                          self.atol)) for on in (1.0, 0.0)]
        th0, span = surf.theta_plus, surf.theta_minus - surf.theta_plus
        earliest = th0 + self.min_touchdown_progress * span
        # segments (phase, theta where it stops or None for touchdown): h_c acts until theta_c; a
        # push splits the segment it falls in
        segments = [(0, out.theta_c, False), (1, None, False)]
        if push is not None:
            th_p = th0 + push.phase * span
            i = 0 if th_p <= out.theta_c else 1
            segments.insert(i, (i, th_p, True))
        ymax, t, r = 0.0, t0, None
        for phase, th_stop, pushed in segments:
            if th_stop is None or theta_of(q) < th_stop:  # (a push exactly at theta_c: nothing to integrate)
                stop = None if th_stop is None else (lambda qq, a=th_stop: theta_of(qq) - a)
                r = simulate_phase(self.model, q, qd, t0=t, stop=stop,
                                   touchdown_ok=lambda qq: theta_of(qq) >= earliest, **common, **phases[phase])
                records.append((frame, r))
                ys = r.y if r.y is not None else [out.output(qq, vv)[0] for qq, vv in zip(r.q, r.qd)]
                ymax = max(ymax, float(np.max(np.abs(ys))))
                q, qd, t = r.q_end, r.qd_end, r.t_end
                if r.touchdown:
                    break
            if pushed:
                qd = qd + push.velocity_jump(self.model, q, frame)
        return r, ymax

    def _nominal_control(self, gait, out, hc_on: float):
        """u*(q, qd) of the controller's model (its compiled closed loop), whatever the plant's M, h."""
        from .closed_loop import compiled_closed_loop
        from .codegen import FastCall
        f = FastCall(compiled_closed_loop(self.controller, gait.degree)["closed_loop"])
        f(np.zeros(18), out.path_params(), hc_on, self.kp, self.kd)

        def control(q, qd, M, h):
            return f(np.concatenate([q, qd]))[2].copy()
        return control

    def stride(self, gait: GaitParams, state: WalkState, push: Push | None = None) -> StrideOutcome:
        """Impact, left step (+beta), impact, right step (-beta, mirrored coordinates).

        Args:
            gait: the primitive.
            state: the pre-impact state that ends the previous stride.
            push: an impulse during the stride, or None.
        Returns:
            StrideOutcome.
        Raises:
            GaitFailure: a fall, named.
        """
        surf = self.surface(gait)
        if self.feedback is not None:  # same S cap Z: the law moves interior coefficients only
            gait = self.feedback.adjust(gait, state.z)
        m = self.model
        records: list = []
        q, qd, frame = state.q, state.qd, state.frame
        com_start = frame.point(m.com(q))
        t, ymax, heading_start = 0.0, 0.0, None
        for k, sign in enumerate((1.0, -1.0)):
            imp = impact(m, q, qd)
            frame = Frame(frame.point(imp.swing_toe), not frame.mirrored)
            q, qd = imp.q, imp.qd
            if heading_start is None:
                heading_start = frame.yaw(m.heading(q))
            r, y = self._step(gait, surf, q, qd, frame, sign, t, records, k,
                              push if push is not None and push.step == k else None)
            ymax = max(ymax, y)
            q, qd, t = r.q_end, r.qd_end, r.t_end
        end = WalkState(q, qd, frame)
        heading_end = frame.yaw(m.heading(q))
        return StrideOutcome(end, end.z, com_start, frame.point(m.com(q)), heading_start, heading_end,
                             t, ymax, records)

    def walk(self, gaits: list[GaitParams], state: WalkState) -> list[StrideOutcome]:
        """Strides with the given primitive sequence (one gait per stride)."""
        out = []
        for g in gaits:
            o = self.stride(g, state)
            out.append(o)
            state = o.state
        return out


def replay_full(fo: FullOrderModel, gaits: list[GaitParams], primitives, z0, pose0, pushes=None):
    """Run a primitive sequence on the full-order model from a plan's root node.

    Args:
        fo: the closed loop.
        gaits: the library's gaits, indexed by primitive.
        primitives: the primitive index of each stride.
        z0: the reduced state (q1', theta') at the root (rad/s).
        pose0: the root pose (X [m], Y [m], Theta [rad]).
        pushes: {stride index: Push}, or None.
    Yields:
        (stride index, primitive, StrideOutcome); a fall raises GaitFailure.
    """
    prims = [int(p) for p in primitives]
    pushes = pushes or {}
    state = fo.initial_state(gaits[prims[0] if prims else 0], z0, tuple(pose0))
    for k, p in enumerate(prims):
        o = fo.stride(gaits[p], state, pushes.get(k))
        yield k, p, o
        state = o.state


def sway_margin(fo: FullOrderModel, gaits: list[GaitParams], fixed_points) -> float:
    """Largest distance of the CoM from the chord of its stride over the primitives' orbits.

    The planner checks straight segments between stride endpoints (Section V-B); inflating the
    obstacles by this much more keeps the executed, swaying CoM path clear as well.

    Args:
        fo: the closed loop (its n_samples sets the sampling).
        gaits: the primitives' gaits.
        fixed_points: their fixed points z*_p (rad/s).
    Returns:
        The margin (m).
    """
    worst = 0.0
    for g, z in zip(gaits, fixed_points):
        o = fo.stride(g, fo.initial_state(g, z))
        a, b = o.com_start[:2], o.com_end[:2]
        d = (b - a) / np.linalg.norm(b - a)
        c = o.com_path(fo.model)[:, :2] - a
        worst = max(worst, float(np.max(np.abs(d[0] * c[:, 1] - d[1] * c[:, 0]))))
    return worst
