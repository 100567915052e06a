"""The impact map Delta of (2)-(3): rigid, perfectly inelastic swing-toe touchdown.

Solved in extended coordinates q_e = (p_toe, q) with the impulse balance
    M_e (qd_e+ - qd_e-) = J2' F,   J2 qd_e+ = 0,
where J2 is the swing toe's translational Jacobian; then relabeled and mirrored (``mirror.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .mirror import relabel
from .robot import BipedModel


@dataclass(frozen=True)
class ImpactResult:
    q: np.ndarray  # post-impact configuration, next step's model coordinates
    qd: np.ndarray  # post-impact velocity, next step's model coordinates
    impulse: np.ndarray  # impulse of the ground on the new stance toe (current model frame), N s
    old_toe_velocity: np.ndarray  # velocity of the old stance toe just after impact (lift-off)
    qd_e_plus: np.ndarray  # extended post-impact velocity in the current coordinates
    swing_toe: np.ndarray  # touchdown point in the current model frame


def impact(model: BipedModel, q: np.ndarray, qd: np.ndarray) -> ImpactResult:
    """Apply Delta at the pre-impact state (q, qd) of the current stance."""
    m, d = model.model, model.data
    qe, ve = model.ext(q), model.ext(qd)
    M = pin.crba(m, d, qe)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(m, d, qe)
    pin.updateFramePlacements(m, d)
    fid = model.fid["swing_toe"]
    J2 = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    K = np.block([[M, -J2.T], [J2, np.zeros((3, 3))]])
    sol = np.linalg.solve(K, np.concatenate([M @ ve, np.zeros(3)]))
    ve_plus, F = sol[:12], sol[12:]
    tib = model.body_fid["swing_tibia"]
    R = d.oMf[tib].rotation.copy()
    Jt = pin.getFrameJacobian(m, d, tib, pin.LOCAL_WORLD_ALIGNED)
    w = Jt[3:] @ ve_plus
    qn, qdn = relabel(q, ve_plus[3:], R, w)
    return ImpactResult(qn, qdn, F, ve_plus[:3].copy(), ve_plus, d.oMf[fid].translation.copy())
