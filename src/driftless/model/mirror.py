"""Left/right stance switching: relabeling and mirror symmetry (docs/architecture.md §2).

Right stance is the left-stance model in mirrored coordinates: reflecting the robot in its sagittal
plane (world y -> -y about the stance toe) maps a right-stance configuration to a left-stance one
with the yaw and roll angles negated (``MIRROR_SIGNS``). A physical point X of a step whose model
frame is mirrored is recovered as X = p_toe + S x with S = diag(1, -1, 1).
"""

from __future__ import annotations

import numpy as np

from .chain import MIRROR_SIGNS

S_MIRROR = np.diag([1.0, -1.0, 1.0])


def mirror_state(q: np.ndarray, qd: np.ndarray | None = None):
    """Right-stance coordinates <-> mirrored left-stance coordinates (an involution)."""
    qm = MIRROR_SIGNS * q
    return qm if qd is None else (qm, MIRROR_SIGNS * qd)


def zyx_euler(R: np.ndarray) -> np.ndarray:
    """(yaw a, pitch b, roll c) with R = Rz(a) R_{-y}(b) Rx(c), the toe joint's convention."""
    b = np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    a = np.arctan2(R[1, 0], R[0, 0])
    c = np.arctan2(R[2, 1], R[2, 2])
    return np.array([a, b, c])


def euler_rate_matrix(e: np.ndarray) -> np.ndarray:
    """E with omega_world = E (a', b', c') for the toe's yaw/pitch(-y)/roll sequence."""
    a, b, _ = e
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    ez = np.array([0.0, 0.0, 1.0])
    ey = -np.array([-sa, ca, 0.0])  # Rz(a) (-e_y)
    # Rz(a) R_{-y}(b) e_x ; R_{-y}(b) = Ry(-b): e_x -> (cos b, 0, sin b)
    ex = np.array([ca * cb, sa * cb, sb])
    return np.column_stack([ez, ey, ex])


def relabel(q: np.ndarray, qd: np.ndarray, R_swing_tibia: np.ndarray, w_swing_tibia: np.ndarray):
    """Swap stance and swing legs after impact and mirror, giving the next step's model coordinates.

    The swing tibia becomes the stance tibia: its orientation gives (q1, q2, q3); the leg joints are
    re-read from the other end: (q4..q9)' = -(q9..q4). Then the mirror (left <-> right stance).
    ``w_swing_tibia`` is the tibia's angular velocity (world axes) just after impact.
    """
    e = zyx_euler(R_swing_tibia)
    ed = np.linalg.solve(euler_rate_matrix(e), w_swing_tibia)
    qn = np.concatenate([e, -q[8:2:-1]])
    qdn = np.concatenate([ed, -qd[8:2:-1]])
    return mirror_state(qn, qdn)
