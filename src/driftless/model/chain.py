"""The kinematic tree of the pinned 9-DoF biped as plain data (docs/architecture.md §2).

One description feeds three builders: the URDF generator (``urdf.py``), Pinocchio (through that URDF,
or programmatically in the tests) and the CasADi symbolic dynamics of the hot loop
(``control/symbolic.py``). Coordinates for left stance, rooted at the stance toe, world Z up, X
forward; every joint frame is aligned with the world at q = 0 (legs straight down from the hips):

    q1 stance yaw (z)        q2 stance pitch (-y)     q3 stance roll (x)    -> stance tibia
    q4 stance knee (-y)      -> stance femur
    q5 stance hip pitch (-y) q6 stance hip roll (x)   -> torso (pelvis + torso, rigid)
    q7 swing hip roll (x)    q8 swing hip pitch (-y)  -> swing femur
    q9 swing knee (-y)       -> swing tibia, swing toe at its end

theta(q) = -q2 - q4/2 is the pitch of the virtual stance leg. ``side=+1`` builds the left-stance
chain (pelvis centre hip_width/2 to the right, -y, of the stance hip); ``side=-1`` the genuine
right-stance chain (hip offset flipped), used only to test the mirror construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import RobotParams

NQ = 9
JOINT_NAMES = (
    "q1_stance_yaw", "q2_stance_pitch", "q3_stance_roll", "q4_stance_knee", "q5_stance_hip_pitch",
    "q6_stance_hip_roll", "q7_swing_hip_roll", "q8_swing_hip_pitch", "q9_swing_knee",
)
# Sign flips that map a right-stance configuration to the mirrored left-stance one: reflecting in
# the sagittal plane (y -> -y) flips rotations about z (yaw) and x (roll), keeps pitch.
MIRROR_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0])
# Relabeling (impact): new q4..q9 = -(old q9..q4)
THETA_GRAD = np.array([0.0, -1.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0])  # d theta / dq


@dataclass(frozen=True)
class Body:
    name: str
    mass: float
    com: tuple[float, float, float]  # in the link frame
    inertia: tuple[float, float, float]  # principal, about the CoM, axes aligned with the link frame


@dataclass(frozen=True)
class Joint:
    name: str
    axis: tuple[float, float, float]
    origin: tuple[float, float, float]  # joint frame origin in the parent joint's frame
    child: str  # link name
    body: Body | None  # None: massless link


@dataclass(frozen=True)
class Chain:
    joints: tuple[Joint, ...]
    frames: dict  # name -> (link name, offset in that link frame)
    gravity: float


def build_chain(p: RobotParams, side: int = 1) -> Chain:
    """The serial chain for stance ``side`` (+1 left, -1 right) from the physical parameters."""
    if side not in (1, -1):
        raise ValueError("side must be +1 (left stance) or -1 (right stance)")
    lt, lf, w = p.tibia_length, p.femur_length, p.hip_width
    ct, cf = p.tibia_com_fraction, p.femur_com_fraction
    Z = (0.0, 0.0, 0.0)
    X, MY, ZA = (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)
    stance_tibia = Body("stance_tibia", p.tibia_mass, (0.0, 0.0, lt * (1.0 - ct)), p.tibia_inertia)
    stance_femur = Body("stance_femur", p.femur_mass, (0.0, 0.0, lf * (1.0 - cf)), p.femur_inertia)
    torso = Body("torso", p.torso_mass, (0.0, -side * w / 2, p.torso_com_height), p.torso_inertia)
    swing_femur = Body("swing_femur", p.femur_mass, (0.0, 0.0, -lf * cf), p.femur_inertia)
    swing_tibia = Body("swing_tibia", p.tibia_mass, (0.0, 0.0, -lt * ct), p.tibia_inertia)
    joints = (
        Joint(JOINT_NAMES[0], ZA, Z, "stance_yaw_link", None),
        Joint(JOINT_NAMES[1], MY, Z, "stance_pitch_link", None),
        Joint(JOINT_NAMES[2], X, Z, "stance_tibia", stance_tibia),
        Joint(JOINT_NAMES[3], MY, (0.0, 0.0, lt), "stance_femur", stance_femur),
        Joint(JOINT_NAMES[4], MY, (0.0, 0.0, lf), "stance_hip_link", None),
        Joint(JOINT_NAMES[5], X, Z, "torso", torso),
        Joint(JOINT_NAMES[6], X, (0.0, -side * w, 0.0), "swing_hip_link", None),
        Joint(JOINT_NAMES[7], MY, Z, "swing_femur", swing_femur),
        Joint(JOINT_NAMES[8], MY, (0.0, 0.0, -lf), "swing_tibia", swing_tibia),
    )
    frames = {
        "swing_toe": ("swing_tibia", (0.0, 0.0, -lt)),
        "pelvis": ("torso", (0.0, -side * w / 2, 0.0)),
        "stance_knee": ("stance_femur", Z),
        "stance_hip": ("torso", Z),
        "swing_hip": ("swing_femur", Z),
        "swing_knee": ("swing_tibia", Z),
        "torso_top": ("torso", (0.0, -side * w / 2, 2 * p.torso_com_height)),
    }
    return Chain(joints, frames, p.gravity)
