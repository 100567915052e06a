"""MuJoCo's plant of the biped and the map between its state and the model's stance-pinned
coordinates (docs/mujoco.md).

The plant is the free-floating biped of ``model.mjcf.floating_mjcf`` with soft contact between its
foot plates and the ground. The model's q1..q3 are the stance tibia's world orientation (yaw,
pitch about -y, roll), q4..q9 the joint angles, mirrored for right stance; qd comes by central
differences of that map along MuJoCo's velocity. ``mujoco`` is imported here, at the top: this
module is loaded only when a MuJoCo walker is built (``walk.spec``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..model.mirror import S_MIRROR, zyx_euler
from ..model.mjcf import LEGS, PLATE_HALF_M, floating_mjcf
from ..model.params import RobotParams
from ..model.robot import BipedModel
from .mujoco_loop import Loop
from .outcome import Frame

OTHER_LEG = {"left": "right", "right": "left"}


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rmy(a):
    """Rotation by a about -y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def xyz_angles(R: np.ndarray) -> tuple[float, float, float]:
    """(c, d, e) with R = Rx(c) R_{-y}(d) Rz(e) (a foot's roll, pitch and yaw joints, tibia to plate).

    Args:
        R: a rotation matrix.
    Returns:
        The three angles (rad).
    """
    a, b, c = (float(x) for x in zyx_euler(R.T))  # R^T = Rz(-e) R-y(-d) Rx(-c)
    return -c, -b, -a


def level_angles(R_tibia: np.ndarray, heading: float) -> tuple[float, float, float]:
    """The (roll, pitch, yaw) joint angles that put a foot's plate level with yaw ``heading``
    under its tibia's world orientation.

    Args:
        R_tibia: the tibia's rotation (world); heading: the plate's yaw (rad).
    Returns:
        The three angles (rad).
    """
    return xyz_angles(R_tibia.T @ _rz(heading))


class MujocoBiped:
    """The MuJoCo plant: its model and data, the coordinate map, contact forces and motor commands.

    Args:
        params: the robot whose MJCF MuJoCo simulates.
    """

    def __init__(self, params: RobotParams):
        self.m = mujoco.MjModel.from_xml_string(floating_mjcf(params))
        self.d = mujoco.MjData(self.m)
        self.scratch = mujoco.MjData(self.m)
        m = self.m
        self.qadr = {m.joint(i).name: int(m.jnt_qposadr[i]) for i in range(m.njnt)}
        self.vadr = {m.joint(i).name: int(m.jnt_dofadr[i]) for i in range(m.njnt)}
        self.act = {m.actuator(i).name: i for i in range(m.nu)}
        self.body = {n: m.body(n).id for n in ("torso", *(f"{leg}_{b}" for leg in LEGS for b in ("femur", "tibia", "foot")))}
        self.plate = {leg: m.geom(f"{leg}_plate").id for leg in LEGS}
        self.leg_length = params.tibia_length + params.femur_length
        self.mass = float(m.body_subtreemass[self.body["torso"]])

    def loop(self) -> Loop:
        """A ``mujoco_loop.Loop`` with this plant's addresses and signs (the coordinate and motor
        maps of ``model_q`` and ``apply``, for both stances)."""
        L = Loop()
        a, v, act = self.qadr, self.vadr, self.act
        for st, stance in enumerate(LEGS):
            swing, r = OTHER_LEG[stance], -1.0 if stance == "right" else 1.0
            joints = [(stance, "knee", -1.0), (stance, "hip_pitch", -1.0), (stance, "hip_roll", -r),
                      (swing, "hip_roll", r), (swing, "hip_pitch", 1.0), (swing, "knee", 1.0)]
            for k, (leg, j, sign) in enumerate(joints):
                L.q_adr[6 * st + k], L.v_adr[6 * st + k], L.q_sign[6 * st + k] = a[f"{leg}_{j}"], v[f"{leg}_{j}"], sign
            motors = [(stance, "ankle_roll", -r), (stance, "knee", -1.0), (stance, "hip_pitch", -1.0),
                      (stance, "hip_roll", -r), (swing, "hip_roll", r), (swing, "hip_pitch", 1.0), (swing, "knee", 1.0)]
            for k, (leg, j, sign) in enumerate(motors):
                L.act[7 * st + k], L.act_sign[7 * st + k] = act[f"{leg}_{j}"], sign
            for k, j in enumerate(("ankle_roll", "ankle_pitch", "ankle_yaw")):
                L.hold_act[3 * st + k], L.hold_qadr[3 * st + k] = act[f"{stance}_{j}"], a[f"{stance}_{j}"]
            L.tibia[st], L.foot[st], L.plate[st] = self.body[f"{stance}_tibia"], self.body[f"{stance}_foot"], self.plate[stance]
        L.torso, L.plate_half, L.leg_length = self.body["torso"], PLATE_HALF_M, self.leg_length
        return L

    # --- the coordinate map ----------------------------------------------------------------------

    def _leg_angles(self, qpos, leg):
        """(hip roll, hip pitch, knee) of a leg in a MuJoCo qpos."""
        a = self.qadr
        return tuple(qpos[a[f"{leg}_{j}"]] for j in ("hip_roll", "hip_pitch", "knee"))

    def model_q(self, qpos, stance: str) -> np.ndarray:
        """The model's q (left-stance convention; mirrored for right stance) of a MuJoCo qpos.

        Args:
            qpos: MuJoCo's positions; stance: "left" or "right".
        Returns:
            (9,) q.
        """
        sd = self.scratch
        sd.qpos[:] = qpos
        mujoco.mj_kinematics(self.m, sd)
        mir = stance == "right"
        R = sd.xmat[self.body[f"{stance}_tibia"]].reshape(3, 3)
        if mir:
            R = S_MIRROR @ R @ S_MIRROR
        q1, q2, q3 = (float(x) for x in zyx_euler(R))
        r = -1.0 if mir else 1.0  # rolls flip in the mirror
        aS, bS, kS = self._leg_angles(qpos, stance)
        aW, bW, kW = self._leg_angles(qpos, OTHER_LEG[stance])
        return np.array([q1, q2, q3, -kS, -bS, -r * aS, r * aW, bW, kW])

    def model_state(self, stance: str, fd_step: float) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) of the model from MuJoCo's current state (qd by central differences).

        Args:
            stance: "left" or "right"; fd_step: the differences' step.
        Returns:
            (q (9,), qd (9,)).
        """
        m, d = self.m, self.d
        q = self.model_q(d.qpos, stance)
        plus, minus = d.qpos.copy(), d.qpos.copy()
        mujoco.mj_integratePos(m, plus, d.qvel, fd_step)
        mujoco.mj_integratePos(m, minus, d.qvel, -fd_step)
        dq = self.model_q(plus, stance) - self.model_q(minus, stance)
        dq[0] = (dq[0] + np.pi) % (2 * np.pi) - np.pi
        return q, dq / (2 * fd_step)

    def _qpos_of(self, q, frame: Frame, model: BipedModel, heading: float) -> np.ndarray:
        """MuJoCo positions that put the robot at the model's q in ``frame``, plates level with yaw
        ``heading`` (the stance plate, right for a mirrored frame, on the ground under the toe)."""
        mir = frame.mirrored
        stance = "right" if mir else "left"
        r = -1.0 if mir else 1.0
        qpos = np.zeros(self.m.nq)
        a = self.qadr

        def world(Rm):
            return S_MIRROR @ Rm @ S_MIRROR if mir else Rm
        angles = {stance: (-r * q[5], -q[4], -q[3]), OTHER_LEG[stance]: (r * q[6], q[7], q[8])}
        for leg, (roll, pitch, knee) in angles.items():
            qpos[a[f"{leg}_hip_roll"]], qpos[a[f"{leg}_hip_pitch"]], qpos[a[f"{leg}_knee"]] = roll, pitch, knee
        R_torso = world(model.body_rotation(q, "torso"))
        qpos[0:3] = frame.point(model.frame_position(q, "pelvis"))
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R_torso.ravel())
        qpos[3:7] = quat
        # the plates: level, yaw = heading, from each tibia's world orientation
        sd = self.scratch
        sd.qpos[:] = qpos
        mujoco.mj_kinematics(self.m, sd)
        for leg in LEGS:
            Rt = sd.xmat[self.body[f"{leg}_tibia"]].reshape(3, 3)
            c, dd, e = level_angles(Rt, heading)
            qpos[a[f"{leg}_ankle_roll"]], qpos[a[f"{leg}_ankle_pitch"]], qpos[a[f"{leg}_ankle_yaw"]] = c, dd, e
        return qpos

    def set_state(self, q, qd, frame: Frame, model: BipedModel, heading: float, fd_step: float):
        """Put MuJoCo in the model's state (q, qd) in ``frame`` (velocities by central differences
        of the same map, so the plates keep still), everything else as a fresh simulation's (time
        0, no warm start, no applied force).

        Args:
            q, qd: the model's state; frame: its world frame (mirrored: right stance);
            model: the plant's kinematics; heading: the plates' yaw (rad); fd_step: the
            differences' step.
        """
        m, d = self.m, self.d
        qpos = self._qpos_of(q, frame, model, heading)
        plus = self._qpos_of(q + fd_step * qd, frame, model, heading)
        minus = self._qpos_of(q - fd_step * qd, frame, model, heading)
        qvel = np.zeros(m.nv)
        mujoco.mj_differentiatePos(m, qvel, 2 * fd_step, minus, plus)
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)

    # --- contact ---------------------------------------------------------------------------------

    def plate_force(self, leg: str) -> float:
        """Normal force of the ground on a plate (N)."""
        gid, total, f = self.plate[leg], 0.0, np.zeros(6)
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            if gid in (c.geom1, c.geom2):
                mujoco.mj_contactForce(self.m, self.d, i, f)
                total += f[0]
        return float(total)

    def ground_force(self, leg: str | None = None) -> np.ndarray:
        """The force of the ground on a plate (or on the robot, leg None), world axes (N).

        Args:
            leg: "left", "right" or None (both plates).
        Returns:
            (3,) force.
        """
        total, f = np.zeros(3), np.zeros(6)
        plates = tuple(self.plate.values()) if leg is None else (self.plate[leg],)
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            if c.geom1 in plates or c.geom2 in plates:
                mujoco.mj_contactForce(self.m, self.d, i, f)
                world = c.frame.reshape(3, 3).T @ f[:3]  # the frame's rows are the normal and tangents
                total += world if c.geom2 in plates else -world  # the force acts on geom2
        return total

    def com_velocity(self) -> np.ndarray:
        """The robot's CoM velocity at the current state (world, m/s), computed on a scratch copy
        (after ``mj_step`` MuJoCo's own body velocities are those of the step's start)."""
        sd = self.scratch
        sd.qpos[:], sd.qvel[:] = self.d.qpos, self.d.qvel
        mujoco.mj_kinematics(self.m, sd)
        mujoco.mj_comPos(self.m, sd)
        mujoco.mj_comVel(self.m, sd)
        mujoco.mj_subtreeVel(self.m, sd)
        return sd.subtree_linvel[self.body["torso"]].copy()

    # --- torques ---------------------------------------------------------------------------------

    def hold_swing_foot(self, stance: str, kd: float):
        """Give the swing foot's joints the holding PD's D term ``kd``, as joint damping (MuJoCo
        integrates it implicitly; the plate is light), and the stance foot's joints none. Called
        when the stance changes."""
        for j in ("ankle_roll", "ankle_pitch", "ankle_yaw"):
            self.m.dof_damping[self.vadr[f"{OTHER_LEG[stance]}_{j}"]] = kd
            self.m.dof_damping[self.vadr[f"{stance}_{j}"]] = 0.0

    def push_force(self, impulse: np.ndarray, duration_s: float):
        """Apply ``impulse`` (world, N s) on the pelvis, spread over ``duration_s``: a force on the
        torso body at the pelvis point, its origin (MuJoCo applies ``xfrc_applied`` at the body's
        CoM, so the force's moment about it comes with it). Cleared by ``clear_push``."""
        F = np.asarray(impulse, float) / duration_s
        b = self.body["torso"]
        arm = self.d.xpos[b] - self.d.xipos[b]
        self.d.xfrc_applied[self.body["torso"]] = np.concatenate([F, np.cross(arm, F)])

    def clear_push(self):
        """No external force."""
        self.d.xfrc_applied[:] = 0.0
