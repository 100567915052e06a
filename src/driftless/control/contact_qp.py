"""Torques that track a planned motion under the contacts the robot has (the step back's
controller, ``control.step_back``): a quadratic program over (q'', u, lambda) solved by Clarabel.

In single support the stance toe is pinned (the model's own constraint) and the swing toe is
free; in double support the swing toe is held too, at a point on the ground, with a force lambda
of the ground on it. The QP minimises sum_i w_i |A_i q'' - b_i|^2 + w_u |u|^2 (tasks: desired
accelerations) subject to the pinned dynamics (1) with the rear toe's force,
M q'' + h = B u + J_rear^T lambda, the rear toe's acceleration J q'' + J' q' = -k_d J q' -
k_p (p - p_hold) in double support (lambda = 0 in single support), and the limits of the robot:
each toe's force in a pyramid inscribed in the friction cone of ``mu`` with at least ``min_force``
of normal force, the stance ankle-roll torque within the plate (|u3| <= max_cop F_z) and every
torque within the motors' limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
import pinocchio as pin
from scipy import sparse

from ..model.robot import B_MATRIX, BipedModel

@dataclass(frozen=True)
class ContactTerms:
    """The pinned dynamics and the swing toe at (q, q'): M (9x9), h (9), the first three rows of
    the extended dynamics (the stance toe's force: F = Mf q'' + hf - lambda), the swing toe's
    position p, Jacobian J (3x9), J' q' and velocity v (model frame)."""

    M: np.ndarray
    h: np.ndarray
    Mf: np.ndarray
    hf: np.ndarray
    p: np.ndarray
    J: np.ndarray
    Jdqd: np.ndarray
    v: np.ndarray

    @classmethod
    def at(cls, model: BipedModel, q, qd) -> "ContactTerms":
        """The terms of ``model`` at (q, q').

        Args:
            model: the robot; q, qd: its state (model coordinates).
        Returns:
            ContactTerms.
        """
        m, d = model.model, model.data
        qe, ve = model.ext(q), model.ext(qd)
        M = pin.crba(m, d, qe)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(m, d, qe, ve)
        pin.forwardKinematics(m, d, qe, ve, np.zeros(12))
        pin.computeJointJacobians(m, d, qe)
        pin.updateFramePlacements(m, d)
        fid = model.fid["swing_toe"]
        J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3, 3:].copy()
        a = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear.copy()
        return cls(M[3:, 3:].copy(), h[3:].copy(), M[:3, 3:].copy(), h[:3].copy(), d.oMf[fid].translation.copy(),
                   J, a, J @ np.asarray(qd, float))

    def hold_acceleration(self, hold: np.ndarray, gains: tuple[float, float]) -> np.ndarray:
        """The swing toe's acceleration that keeps it at ``hold``, with drift correction
        -kd v - kp (p - hold) (gains (kp, kd), 1/s^2 and 1/s)."""
        kp, kd = gains
        return -self.Jdqd - kd * self.v - kp * (self.p - hold)

    def accelerations(self, u, hold: np.ndarray | None, gains: tuple[float, float] = (0.0, 0.0)):
        """The plant's q'' under torques u, and the rear toe's force (zero in single support).

        Args:
            u: (7) torques (N m); hold: the held rear toe's point, or None (single support);
            gains: the hold's drift correction (``hold_acceleration``).
        Returns:
            (q'' (9), lambda (3), N).
        """
        if hold is None:
            return np.linalg.solve(self.M, B_MATRIX @ u - self.h), np.zeros(3)
        K = np.block([[self.M, -self.J.T], [self.J, np.zeros((3, 3))]])
        sol = np.linalg.solve(K, np.concatenate([B_MATRIX @ u - self.h, self.hold_acceleration(hold, gains)]))
        return sol[:9], sol[9:]

    def stance_force(self, qdd, lam) -> np.ndarray:
        """The ground's force on the stance toe (model frame, N)."""
        return self.Mf @ qdd + self.hf - lam


def contact_torques(terms: ContactTerms, tasks, hold: np.ndarray | None, mu: float, max_cop: float,
                    max_torque: float, min_force: float = 5.0, torque_weight: float = 1e-5,
                    hold_gains: tuple[float, float] = (0.0, 0.0)):
    """The QP of the module docstring.

    Args:
        terms: the dynamics at the state; tasks: (A (n x 9), b (n), weight) desired accelerations;
        hold: the rear toe's point in double support, or None (single support); hold_gains: its
            drift correction (``ContactTerms.hold_acceleration``);
        mu: the friction coefficient of the pyramids (inscribed: mu / sqrt 2 per axis);
        max_cop: the plate's lateral centre of pressure (m); max_torque: the motors' limit (N m);
        min_force: the least normal force at a toe in contact (N); torque_weight: w_u.
    Returns:
        (u (7), lambda (3), the stance toe's force (3)), or None where no torques meet the limits.
    """
    n = 19
    P = np.zeros((n, n))
    c = np.zeros(n)
    for A, b, w in tasks:
        P[:9, :9] += w * A.T @ A
        c[:9] -= w * A.T @ b
    P[9:16, 9:16] += torque_weight * np.eye(7)
    P[16:, 16:] += 1e-6 * np.eye(3)
    eq = np.zeros((12, n))
    beq = np.zeros(12)
    eq[:9, :9], eq[:9, 9:16], eq[:9, 16:], beq[:9] = terms.M, -B_MATRIX, -terms.J.T, -terms.h
    if hold is None:
        eq[9:, 16:] = np.eye(3)
    else:
        eq[9:, :9], beq[9:] = terms.J, terms.hold_acceleration(hold, hold_gains)
    front = np.zeros((3, n))
    front[:, :9], front[:, 16:] = terms.Mf, -np.eye(3)
    f0 = terms.hf
    rows, rhs = [], []
    k = mu / np.sqrt(2.0)

    def cone(F, F0):  # F v + F0 in the pyramid, normal at least min_force
        rows.append(-F[2])
        rhs.append(F0[2] - min_force)
        for i in (0, 1):
            for s in (1.0, -1.0):
                rows.append(s * F[i] - k * F[2])
                rhs.append(k * F0[2] - s * F0[i])
    cone(front, f0)
    for s in (1.0, -1.0):
        e = np.zeros(n)
        e[9] = s
        rows.append(e - max_cop * front[2])
        rhs.append(max_cop * f0[2])
    for i in range(7):
        for s in (1.0, -1.0):
            e = np.zeros(n)
            e[9 + i] = s
            rows.append(e)
            rhs.append(max_torque)
    if hold is not None:
        rear = np.zeros((3, n))
        rear[:, 16:] = np.eye(3)
        cone(rear, np.zeros(3))
    A = sparse.csc_matrix(np.vstack([eq, np.array(rows)]))
    b = np.concatenate([beq, rhs])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    sol = clarabel.DefaultSolver(sparse.csc_matrix(np.triu(P + 1e-9 * np.eye(n))), c, A, b,
                                 [clarabel.ZeroConeT(12), clarabel.NonnegativeConeT(len(rows))], settings).solve()
    if str(sol.status) != "Solved":
        return None
    x = np.asarray(sol.x)
    return x[9:16].copy(), x[16:].copy(), front @ x + f0
