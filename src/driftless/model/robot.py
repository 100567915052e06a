"""BipedModel: Pinocchio dynamics and kinematics of the pinned biped (paper (1)).

See docs/architecture.md §2 for the coordinates and the model frame.

The Pinocchio model is built from the generated URDF with a 3-D translation root joint, i.e. in the
*extended* coordinates q_e = (p_toe, q1..q9) of the impact map (2)-(3). The pinned swing-phase
dynamics M(q) qdd + h(q, qd) = B u of (1) are the lower-right 9x9 block at p_toe = 0, and the first
three rows give the ground reaction force on the stance toe. Everything is expressed in the model
frame: origin at the stance toe, axes along the world's (right stance: mirrored, see ``mirror.py``).
"""

from __future__ import annotations

import os
import tempfile
from functools import cached_property

import numpy as np
import pinocchio as pin

from .params import RobotParams
from .chain import NQ, build_chain
from .urdf import urdf_string
from ..artifacts import content_hash

B_MATRIX = np.vstack([np.zeros((2, 7)), np.eye(7)])  # input matrix of (1): q3..q9 actuated


def build_pinocchio(params: RobotParams, side: int = 1, extended: bool = True) -> pin.Model:
    """Load the generated URDF with Pinocchio's URDF parser (optionally with a translation root)."""
    text = urdf_string(params, side)
    fd, path = tempfile.mkstemp(suffix=".urdf")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        model = pin.buildModelFromUrdf(path, pin.JointModelTranslation()) if extended \
            else pin.buildModelFromUrdf(path)
    finally:
        os.unlink(path)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    return model


class BipedModel:
    """Dynamics and kinematics of the pinned 9-DoF biped for one stance (left by default).

    Right stance is never a second model in the pipeline: it is the left model in mirrored
    coordinates (``mirror.py``). ``side=-1`` exists to test that construction.
    """

    nq = NQ
    nu = 7

    def __init__(self, params: RobotParams | None = None, side: int = 1):
        self.params = params or RobotParams()
        self.side = side
        self.chain = build_chain(self.params, side)
        self.model = build_pinocchio(self.params, side, extended=True)
        self.data = self.model.createData()
        f = self.model.getFrameId
        self.fid = {name: f(name) for name in self.chain.frames}
        self.body_fid = {j.child: f(j.child) for j in self.chain.joints if j.body is not None}

    @cached_property
    def params_hash(self) -> str:
        return content_hash({"params": self.params.to_dict(), "side": self.side})

    # --- helpers -------------------------------------------------------------------------------
    @staticmethod
    def ext(q: np.ndarray) -> np.ndarray:
        return np.concatenate([np.zeros(3), q])

    @cached_property
    def total_mass(self) -> float:
        return float(sum(self.model.inertias[i].mass for i in range(self.model.njoints)))

    # --- dynamics (1) --------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Pinned inertia matrix M(q), 9x9, symmetric positive definite."""
        M = pin.crba(self.model, self.data, self.ext(q))
        M = np.triu(M) + np.triu(M, 1).T
        return M[3:, 3:].copy()

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """h(q, qd) = C(q, qd) qd + G(q) of the pinned dynamics."""
        return pin.nonLinearEffects(self.model, self.data, self.ext(q), self.ext(qd))[3:].copy()

    def extended_terms(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Extended 12x12 inertia matrix and bias forces at p_toe = 0, p_toe' = 0."""
        qe, ve = self.ext(q), self.ext(qd)
        M = pin.crba(self.model, self.data, qe)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(self.model, self.data, qe, ve)
        return M, h

    def forward_dynamics(self, q, qd, u) -> np.ndarray:
        """qdd of the swing phase (1) under torques u (7) on q3..q9."""
        M = self.mass_matrix(q)
        return np.linalg.solve(M, B_MATRIX @ u - self.nonlinear_effects(q, qd))

    def ground_reaction(self, q, qd, qdd) -> np.ndarray:
        """Force (world axes, N) the ground applies on the stance toe to keep it pinned."""
        qe, ve = self.ext(q), self.ext(qd)
        tau = pin.rnea(self.model, self.data, qe, ve, self.ext(qdd))
        return tau[:3].copy()

    def energy(self, q, qd) -> float:
        """Total mechanical energy (kinetic + potential, potential zero at the toe's height)."""
        qe, ve = self.ext(q), self.ext(qd)
        ke = pin.computeKineticEnergy(self.model, self.data, qe, ve)
        pe = pin.computePotentialEnergy(self.model, self.data, qe)
        return float(ke + pe)

    # --- kinematics ----------------------------------------------------------------------------
    def com(self, q) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, self.ext(q)).copy()

    def com_velocity(self, q, qd) -> np.ndarray:
        pin.centerOfMass(self.model, self.data, self.ext(q), self.ext(qd))
        return self.data.vcom[0].copy()

    def angular_momentum(self, q, qd) -> np.ndarray:
        """The robot's angular momentum about the stance toe (the origin), model axes (kg m^2/s):
        the centroidal angular momentum plus m c x v_c."""
        qe, ve = self.ext(q), self.ext(qd)
        h = pin.computeCentroidalMomentum(self.model, self.data, qe, ve)
        return h.angular + np.cross(self.data.com[0], h.linear)

    def _placements(self, q):
        pin.framesForwardKinematics(self.model, self.data, self.ext(q))

    def frame_position(self, q, name: str) -> np.ndarray:
        self._placements(q)
        return self.data.oMf[self.fid[name]].translation.copy()

    def frame_rotation(self, q, name: str) -> np.ndarray:
        self._placements(q)
        fid = self.fid.get(name, self.body_fid.get(name))
        return self.data.oMf[fid].rotation.copy()

    def body_rotation(self, q, body: str) -> np.ndarray:
        self._placements(q)
        return self.data.oMf[self.body_fid[body]].rotation.copy()

    def swing_toe(self, q) -> np.ndarray:
        return self.frame_position(q, "swing_toe")

    def frame_jacobian(self, q, name: str) -> np.ndarray:
        """6x12 Jacobian (linear; angular) of a frame in world-aligned axes, extended coordinates."""
        qe = self.ext(q)
        pin.computeJointJacobians(self.model, self.data, qe)
        pin.updateFramePlacements(self.model, self.data)
        fid = self.fid.get(name, self.body_fid.get(name))
        return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED).copy()

    def swing_toe_velocity(self, q, qd) -> np.ndarray:
        return self.frame_jacobian(q, "swing_toe")[:3, 3:] @ qd

    def heading(self, q) -> float:
        """Yaw of the pelvis x-axis about world z (the heading of docs/architecture.md §4)."""
        R = self.frame_rotation(q, "pelvis")
        return float(np.arctan2(R[1, 0], R[0, 0]))

    def body_positions(self, q) -> dict[str, np.ndarray]:
        """Positions of the named frames (toes, knees, hips, pelvis, torso top) for drawing."""
        self._placements(q)
        out = {name: self.data.oMf[fid].translation.copy() for name, fid in self.fid.items()}
        out["stance_toe"] = np.zeros(3)
        return out
