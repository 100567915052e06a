"""Foot placement (issue 28, item 3; docs/push_recovery.md): where the swing foot lands is chosen
from the measured state by the H-LIP step-to-step law, and the swing leg's outputs are re-targeted
to land there; or, after a push, at the nearest of a grid of shifted landing points that the
controller's model predicts to stand (``shifted_landings``, ``law.StepLaw.react``).

The law (Xiong & Ames, "3-D underactuated bipedal walking via H-LIP based gait synthesis and
stepping stabilization", IEEE T-RO 2022; the same gain as the one-step-ahead angular-momentum law
of Gong & Grizzle on Cassie). For a linear inverted pendulum of height z0 and step time T, the
pre-impact state X = (p, v) of the CoM relative to the stance toe maps to the next one by
X_{k+1} = e^{A T} (X_k - (u_k, 0)), u_k the step. The deadbeat choice, in each horizontal axis,

    u = u* + (p - p*) + coth(lambda T) / lambda (v - v*),    lambda = sqrt(g / z0),

brings the pendulum to its orbit X* in two steps. Here X is the controller's prediction of this
step's pre-impact state (the walker integrates the rest of the step on its model), X* the same
prediction of the unpushed step, and u* the library's landing point: zero deviation, zero change.

The landing posture: the stance outputs end as the library's do and the swing knee keeps its
end angle; theta at the touchdown and the swing hip's roll and pitch are solved (Newton) so that
the toe is at the chosen point on the ground. A longer step touches down later in theta, a shorter
one earlier. ``hzd.StepOutputs.landing`` bends the rest of the step's path to that posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GaitFailure
from .gait import configuration

SWING = (4, 5)  # rows of q_a solved for a landing: swing hip roll q7, swing hip pitch q8
NEWTON_TOL_M = 1e-10
NEWTON_ITER = 20
FD_STEP = 1e-7
MAX_THETA_CHANGE_RAD = 0.3  # a landing further in theta from the step's own is out of reach (the
# library's step is 0.44 rad of theta; a 0.15 m longer or shorter step moves theta by about 0.1)
SINGULAR = 1e-6  # the least singular value of the toe's Jacobian (m/rad) Newton steps with


def hlip_step(dp: np.ndarray, dv: np.ndarray, com_height: float, step_time: float,
              gravity: float = 9.81) -> np.ndarray:
    """The deadbeat H-LIP change of the step (module docstring).

    Args:
        dp: (2,) the predicted pre-impact CoM position relative to the stance toe, less the
            unpushed step's (m; forward, lateral in the stance foot's frame).
        dv: (2,) the same of the CoM velocity (m/s).
        com_height: z0, the pendulum's height (m); step_time: T, one step (s).
        gravity: g (m/s^2).
    Returns:
        (2,) the change of the landing point (m).
    Raises:
        ValueError: a height or step time that is not positive.
    """
    if com_height <= 0 or step_time <= 0:
        raise ValueError(f"H-LIP needs a positive CoM height and step time, got {com_height}, {step_time}")
    lam = math.sqrt(gravity / com_height)
    return np.asarray(dp, float) + np.asarray(dv, float) / (lam * math.tanh(lam * step_time))


@dataclass(frozen=True)
class Landing:
    """A landing posture: theta at the touchdown (rad) and q_a there (7,), with its toe (m)."""

    theta: float
    qa: np.ndarray
    toe: np.ndarray


def landing_posture(model, qa_end: np.ndarray, theta_end: float, target: np.ndarray) -> Landing:
    """The posture that puts the swing toe at ``target`` on the ground (module docstring): theta
    and the swing hip's roll and pitch solved by Newton, the rest of ``qa_end`` kept.

    Args:
        model: the controller's robot (``BipedModel``: its swing-toe kinematics).
        qa_end: (7,) the step's q_a at its touchdown; theta_end: its theta there (rad), where
            Newton starts.
        target: (2,) or (3,) the toe's place relative to the stance toe, stance foot's frame (m;
            its height is the ground, 0).
    Returns:
        Landing.
    Raises:
        GaitFailure ("placement"): no posture of this shape reaches the point within
            ``MAX_THETA_CHANGE_RAD`` of theta_end (out of the leg's reach), named with the point.
    """
    goal = np.array([target[0], target[1], 0.0])
    rows = list(SWING)
    x = np.concatenate([[theta_end], np.asarray(qa_end, float)[rows]])

    def toe(v):
        qa = np.array(qa_end, float)
        qa[rows] = v[1:]
        return model.swing_toe(configuration(v[0], qa)), qa

    for _ in range(NEWTON_ITER):
        p, qa = toe(x)
        err = p - goal
        if np.max(np.abs(err)) < NEWTON_TOL_M and abs(x[0] - theta_end) <= MAX_THETA_CHANGE_RAD:
            return Landing(float(x[0]), qa, p)
        if np.max(np.abs(err)) < NEWTON_TOL_M:
            break
        J = np.column_stack([(toe(x + FD_STEP * e)[0] - p) / FD_STEP for e in np.eye(3)])
        if np.linalg.svd(J, compute_uv=False)[-1] < SINGULAR:
            break
        x = x - np.linalg.solve(J, err)
    raise GaitFailure("placement", f"no landing posture puts the swing toe at ({goal[0]:.3f}, {goal[1]:.3f}) m: "
                      f"out of the leg's reach")


def shifted_landings(model, qa_end: np.ndarray, theta_end: float, shifts, earliest: float):
    """The landings of a step moved by each of ``shifts`` (a generator, lazily: the walker takes
    the first the controller's model predicts to stand, ``law.StepLaw.react``). A shift that no
    posture reaches (``landing_posture``), or that lands at or before ``earliest``, is left out.

    Args:
        model: the controller's robot; qa_end, theta_end: where the step's path ends now ((7,)
            q_a; rad), the landing the shifts move.
        shifts: (dx, dy) pairs, forward and lateral in the stance foot's frame (m), in the order
            they are tried.
        earliest: the least theta a landing may come at (rad; the touchdown rule's, or the
            present theta).
    Yields:
        Landing.
    """
    base = model.swing_toe(configuration(theta_end, qa_end))
    for du in shifts:
        try:
            land = landing_posture(model, qa_end, theta_end, base[:2] + np.asarray(du, float))
        except GaitFailure:
            continue
        if land.theta > earliest:
            yield land


def pre_impact_com(model, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The CoM's horizontal place and velocity relative to the stance toe, in the stance foot's
    frame (the model's, turned back by the stance yaw q1), and its height.

    Args:
        model: the controller's robot; q, qd: a state (model coordinates).
    Returns:
        ((2,) m, (2,) m/s, height m).
    """
    c, v = model.com(q), model.com_velocity(q, qd)
    cs, sn = math.cos(q[0]), math.sin(q[0])
    R = np.array([[cs, sn], [-sn, cs]])
    return R @ c[:2], R @ v[:2], float(c[2])


@dataclass(frozen=True)
class Placement:
    """The foot-placement law (module docstring) with its limits.

    max_shift_m: the largest change of the landing point along each axis (m); min_width_m: the
    least lateral distance of the landing from the stance toe (m; the feet must not cross);
    min_progress: the least fraction of the step's theta range the landing may come at (the
    touchdown rule's); min_change_m: a change below this is no change (m).
    """

    max_shift_m: float
    min_width_m: float
    min_progress: float
    min_change_m: float = 1e-3

    def landing(self, model, surface, end_theta: float, end_qa: np.ndarray, unpushed, pushed,
                theta_now: float) -> Landing | None:
        """Where this step lands: the H-LIP change (``hlip_step``) from the controller's two
        predictions of its pre-impact state, within the limits.

        Args:
            model: the controller's robot; surface: the step's gait surface (its theta range).
            end_theta, end_qa: where the step's path ends now (rad; (7,) q_a): the landing it
                would make, which the change moves.
            unpushed, pushed: the predicted (q-, qd-, time to the touchdown s, ...) of the step on the
                unpushed course and from the measured state.
            theta_now: the present theta (rad).
        Returns:
            Landing, or None (a change below ``min_change_m``; no posture reaches the point; or
            the landing would come before the touchdown rule's least progress).
        """
        (p0, v0, z0), (p1, v1, _) = pre_impact_com(model, *unpushed[:2]), pre_impact_com(model, *pushed[:2])
        span = surface.theta_minus - surface.theta_plus
        left = max(surface.theta_minus - theta_now, 1e-3 * span)
        step_time = unpushed[2] * span / left  # the rest of the step's time scaled to a whole step
        du = np.clip(hlip_step(p1 - p0, v1 - v0, z0, step_time), -self.max_shift_m, self.max_shift_m)
        if np.max(np.abs(du)) < self.min_change_m:
            return None
        base = model.swing_toe(configuration(end_theta, end_qa))
        target = base[:2] + du
        target[1] = math.copysign(max(abs(target[1]), self.min_width_m), base[1])
        try:
            land = landing_posture(model, end_qa, end_theta, target)
        except GaitFailure:
            return None
        earliest = surface.theta_plus + self.min_progress * span
        return land if land.theta > max(theta_now, earliest) else None
