"""The bound of a backward push: can the walker, pushed, still pass over its stance toe?
(issue 28; docs/push_recovery.md)

A point foot gives no torque about the toe, so an impulse P at the point p changes the robot's
angular momentum about the toe by (p - toe) x P and nothing else changes it at once (the ground's
impulse acts at the toe). Take sigma, the angular momentum about the toe along the lateral axis
a = e_z x e_f of the heading e_f: it is the momentum variable of the zero dynamics (Westervelt,
Grizzle et al., Feedback Control of Dynamic Bipedal Robot Locomotion, ch. 5), and on the gait's
virtual constraints it obeys

    d sigma / dt = -m g x_b(theta),    d theta / dt = sigma / I(theta),

with x_b the CoM's distance behind the toe. So sigma^2 / 2 + W(theta) is conserved along the
step, with W(theta) = integral of m g x_b I d theta: a state at theta passes the barrier (the
least sigma, at mid-stance) iff sigma^2 > sigma_o(theta)^2 - sigma_mid^2, where sigma_o is the
unpushed orbit's sigma at theta and sigma_mid the least sigma after it (``stall`` > 0 asks for
theta' >= stall there: sigma_mid^2 - (I_mid stall)^2). A horizontal push along d changes sigma by
-cos(beta) p_z |P| (beta: d from the heading; p_z the push point's height above the toe), so

    J_max(beta) = (sigma - sqrt(sigma_o^2 - sigma_mid^2)) / (-cos(beta) p_z)

for a push with a backward component (cos beta < 0), and no bound (inf) otherwise: forward and
sideways pushes do not make the walker fall back. For a point mass on a rigid leg pushed
perpendicular to the leg this is m L (omega_0 - omega_c) = m L (sqrt(omega_mid^2 + omega_c^2) -
omega_c), omega_c = sqrt(2 g (1 - cos phi_0) / L) (tests/walk/test_bound.py). It is the bound of the gait's own zero
dynamics: a controller that changes the virtual constraints within the step (lowers the CoM,
leans forward) changes W, and a step changes the toe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepBound:
    """The zero-dynamics bound along one unpushed step (module docstring).

    phase: (n,) samples' place in the step's theta range (0: the impact, 1: the touchdown);
    sigma: (n,) angular momentum about the toe along the lateral axis (kg m^2/s); thetadot: (n,)
    theta' (rad/s); push_height: (n,) the pelvis's height above the toe (m); turn: (n,) the
    heading's change since the step's start (rad, world). next: the step after the touchdown (its
    sigma at its start is this step's last times the impact's ratio, the zero dynamics' impact
    map), or None: then only this step's barrier bounds the push.
    """

    phase: np.ndarray
    sigma: np.ndarray
    thetadot: np.ndarray
    push_height: np.ndarray
    turn: np.ndarray
    next: "StepBound | None" = None

    def _index(self, phase: float) -> int:
        return int(np.clip(np.searchsorted(self.phase, phase), 0, len(self.phase) - 1))

    def need(self, i: int, stall: float = 0.0) -> float:
        """The least sigma at sample i that passes this step's barrier (kg m^2/s)."""
        k = i + int(np.argmin(self.sigma[i:]))
        mid = float(self.sigma[k])
        if mid <= 0:
            return math.inf
        inertia = mid / float(self.thetadot[k]) if self.thetadot[k] > 0 else 0.0
        lift = float(self.sigma[i]) ** 2 - mid ** 2 if k > i else 0.0
        return math.sqrt(max(lift + (inertia * stall) ** 2, 0.0))

    def backward(self, phase: float, stall: float = 0.0) -> float:
        """J_max (N s) of a push straight backward at ``phase`` (``stall``: the least theta'
        (rad/s) the walk must keep at mid-stance; 0: the pure barrier): the least of this step's
        barrier and, through the touchdown, the next step's."""
        i = self._index(phase)
        sigma = float(self.sigma[i])
        need = self.need(i, stall)
        if self.next is not None:  # sigma at the touchdown after a push, times the impact ratio,
            end = float(self.sigma[-1])  # must pass the next step's barrier
            ratio = float(self.next.sigma[0]) / end
            need = max(need, math.sqrt(max(sigma ** 2 - end ** 2 + (self.next.need(0, stall) / ratio) ** 2, 0.0)))
        if not math.isfinite(need) or sigma <= 0:
            return 0.0
        return max(sigma - need, 0.0) / float(self.push_height[i])

    def at(self, phase: float, direction_deg: float, stall: float = 0.0) -> float:
        """J_max (N s) of a push ``direction_deg`` from the heading at the step's start (0 forward,
        90 left, 180 backward) at ``phase``: inf for a push that does not slow the walker."""
        i = self._index(phase)
        c = -math.cos(math.radians(direction_deg) - float(self.turn[i]))
        return self.backward(phase, stall) / c if c > 1e-9 else math.inf


def step_bound(model, q: np.ndarray, qd: np.ndarray, mirrored: bool, theta_grad: np.ndarray,
               next: StepBound | None = None) -> StepBound:
    """The StepBound of one unpushed step's samples.

    Args:
        model: the BipedModel (pinned at the stance toe) that walked it.
        q, qd: (n, 9) the step's samples in its model coordinates, in time order.
        mirrored: the step's frame is mirrored (right stance: world yaw is minus model yaw).
        theta_grad: d theta / dq.
        next: the StepBound of the step after its touchdown, or None.
    Returns:
        StepBound.
    """
    theta = q @ theta_grad
    phase = (theta - theta[0]) / (theta[-1] - theta[0])
    sigma, height, yaw = [], [], []
    for qi, qdi in zip(q, qd):
        y = model.heading(qi)
        sigma.append(float(model.angular_momentum(qi, qdi) @ np.array([-math.sin(y), math.cos(y), 0.0])))
        height.append(float(model.frame_position(qi, "pelvis")[2]))
        yaw.append(-y if mirrored else y)
    yaw = np.unwrap(np.array(yaw))
    order = np.argsort(phase, kind="stable")
    return StepBound(phase[order], np.array(sigma)[order], (qd @ theta_grad)[order], np.array(height)[order],
                     (yaw - yaw[0])[order], next)
