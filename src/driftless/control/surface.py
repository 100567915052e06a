"""The switching surface S cap Z of a gait and the impact restricted to it (paper Section IV-A).

On S cap Z the pre-impact configuration is fixed (q = Psi(q1, theta-)) and the velocity is
qd- = A(theta-) z with z = (q1', theta'), so the impact map Delta of (3) restricted to S cap Z is
linear in z: qd+ = D z. Everything here is computed once per gait with Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GaitFailure
from ..model.impact import impact
from ..model.robot import BipedModel
from .gait import GaitParams, configuration
from .bezier import bezier_np
from ..model.mirror import S_MIRROR

TOE_HEIGHT_TOL = 1e-6


@dataclass(frozen=True)
class Surface:
    q_minus: np.ndarray  # pre-impact configuration at q1 = 0 (model coordinates)
    A_minus: np.ndarray  # 9x2, qd- = A_minus z
    q_plus: np.ndarray  # post-impact configuration (next step's model coordinates) for q1- = 0
    D: np.ndarray  # 9x2, post-impact velocity qd+ = D z (next step's coordinates)
    impulse_map: np.ndarray  # 3x2, impulse on the new stance toe = impulse_map z
    liftoff_map: np.ndarray  # 3x2, old stance toe velocity after impact
    theta_plus: float
    theta_minus: float
    swing_toe: np.ndarray  # touchdown point (q1 = 0, current model frame)
    com_minus: np.ndarray  # CoM at touchdown (q1 = 0)
    com_plus: np.ndarray  # CoM just after impact, next step's frame, at q1 = 0
    heading_offset: float  # pelvis yaw minus q1 at the start of a step

    @property
    def qa_plus(self) -> np.ndarray:
        return self.q_plus[2:]


def _rotz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def build_surface(model: BipedModel, gait: GaitParams) -> Surface:
    """Pre-/post-impact postures, the linear impact on S cap Z, and the stride geometry."""

    a = gait.alpha
    qa = a[:, -1]
    q_minus = configuration(gait.theta_minus, qa)
    toe = model.swing_toe(q_minus)
    if abs(toe[2]) > TOE_HEIGHT_TOL:
        raise GaitFailure("no_impact", f"pre-impact posture has the swing toe at height {toe[2]:.3e} m,"
                          f" not on the ground (theta- = {gait.theta_minus:.6f})")
    res0 = impact(model, q_minus, np.zeros(9))
    q_plus = res0.q
    theta_plus = float(-q_plus[1] - q_plus[3] / 2)
    if not theta_plus < gait.theta_minus:
        raise GaitFailure("theta_monotonic", f"theta+ = {theta_plus:.4f} is not below theta- = "
                          f"{gait.theta_minus:.4f}")
    ds = 1.0 / (gait.theta_minus - theta_plus)
    dqa = bezier_np(a, 1.0, 1) * ds
    A = np.zeros((9, 2))
    A[0, 0] = 1.0
    A[1, 1] = -1.0 - dqa[1] / 2
    A[2:, 1] = dqa
    cols = [impact(model, q_minus, A[:, i]) for i in range(2)]
    D = np.column_stack([c.qd for c in cols])
    imp = np.column_stack([c.impulse for c in cols])
    lift = np.column_stack([c.old_toe_velocity for c in cols])
    q_plus0 = q_plus.copy()
    q_plus0[0] = 0.0
    return Surface(
        q_minus=q_minus, A_minus=A, q_plus=q_plus, D=D, impulse_map=imp, liftoff_map=lift,
        theta_plus=theta_plus, theta_minus=float(gait.theta_minus), swing_toe=toe,
        com_minus=model.com(q_minus), com_plus=model.com(q_plus0),
        heading_offset=float(model.heading(q_plus0) - q_plus0[0]),
    )


def to_heading_frame(d: np.ndarray, heading: float) -> np.ndarray:
    """The horizontal part of a world displacement d in the frame rotated by ``heading``."""
    c, s = np.cos(heading), np.sin(heading)
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def stride_displacement(surf: Surface, psi: float, dq1_left: float, dq1_right: float):
    """CoM displacement over a stride, world axes, for a stride starting with stance yaw ``psi``.

    Left step in the world frame, right step in mirrored coordinates (docs/architecture.md §4):
    the touchdown point of the left step is Rz(psi + dL) p2; the right step starts with model yaw
    q_plus[0] - (psi + dL) and ends at that plus dR; its CoM maps back through S = diag(1, -1, 1).
    Returns (dC (3,), heading change dq1 = dL - dR, heading at the start).
    """

    c0 = _rotz(psi) @ surf.com_plus
    p1 = _rotz(psi + dq1_left) @ surf.swing_toe
    q1r_end = surf.q_plus[0] - (psi + dq1_left) + dq1_right
    c_end = p1 + S_MIRROR @ (_rotz(q1r_end) @ surf.com_minus)
    return c_end - c0, dq1_left - dq1_right, psi + surf.heading_offset
