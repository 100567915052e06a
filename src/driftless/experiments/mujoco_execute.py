"""Executing a plan in MuJoCo: the HZD controller on an independent physics engine (docs/mujoco.md).

The plant is MuJoCo's: the free-floating biped of ``model.mjcf.floating_mjcf`` with soft contact
between its foot plates and the ground. Only the controller uses our model. At every simulation
step (``mjcf.TIMESTEP_S``) the controller:

1. reads the stance-pinned model coordinates (q, qd) of (1) from MuJoCo's state (``MujocoBiped``):
   q1..q3 from the stance tibia's world orientation, q4..q9 from the joint angles, mirrored for
   right stance; qd by central differences of that map along MuJoCo's velocity;
2. computes u* plus PD (the compiled closed loop of the nominal model, ``[execute]`` kp, kd) with
   the step's output function, and applies it to the motors; the stance ankle-roll torque u3 is
   saturated so the centre of pressure stays on the plate (``COP_MARGIN``); the swing foot's three
   joints are held level by PD (``mjcf.FOOT_HOLD_*``), the stance foot's yaw and pitch get no torque;
3. switches stance when the swing plate's contact normal force exceeds ``TOUCHDOWN_N`` after the
   step's minimum progress in theta: the output function of the next step (h_c) is built from our
   rigid impact map applied to the measured pre-impact state.

Falls: torso (hip) height below ``FALL_HEIGHT_FRACTION`` of the leg, a stance plate that slides
more than ``SLIP_M`` from where it rests once the impact has settled (``IMPACT_SETTLE_S``), a
stance plate that carries no load for ``LIFT_S``, or a step that does not end within ``STEP_TIMEOUT_S``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.full_order import Frame, FullOrderModel, StrideOutcome, WalkState
from ..control.hzd import StepOutputs, theta_of
from ..errors import GaitFailure
from ..model.impact import impact
from ..model.mirror import S_MIRROR
from ..model.mjcf import FOOT_HOLD_KD, FOOT_HOLD_KP, LEGS, PLATE_HALF_M, floating_mjcf
from ..model.simulate import StepRecord

TOUCHDOWN_N = 5.0  # swing plate normal force that ends a step (N)
FALL_HEIGHT_FRACTION = 0.6
SLIP_M = 0.02
LIFT_S = 0.02
STEP_TIMEOUT_S = 2.0
FD_EPS = 1e-7  # central differences of the coordinate map (the map is smooth; error ~1e-12)
ENGINES = ("model", "mujoco")
COP_MARGIN = 0.9  # the stance ankle-roll torque keeps the centre of pressure within 90 % of the plate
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


def zyx_angles(R: np.ndarray) -> tuple[float, float, float]:
    """(a, b, c) with R = Rz(a) R_{-y}(b) Rx(c) (the model's toe joints q1, q2, q3).

    Args:
        R: a rotation matrix.
    Returns:
        The three angles (rad), b in (-pi/2, pi/2).
    """
    # Rz(a) R-y(b) Rx(c): third column row 2 = ... ; R[2,0] = sin(b) since R-y(b) = Ry(-b)
    b = float(np.arcsin(np.clip(R[2, 0], -1.0, 1.0)))
    a = float(np.arctan2(R[1, 0], R[0, 0]))
    c = float(np.arctan2(R[2, 1], R[2, 2]))
    return a, b, c


def xyz_angles(R: np.ndarray) -> tuple[float, float, float]:
    """(c, d, e) with R = Rx(c) R_{-y}(d) Rz(e) (a foot's roll, pitch and yaw joints, tibia to plate).

    Args:
        R: a rotation matrix.
    Returns:
        The three angles (rad).
    """
    a, b, c = zyx_angles(R.T)  # R^T = Rz(-e) R-y(-d) Rx(-c)
    return -c, -b, -a


class MujocoBiped:
    """The MuJoCo plant and the map between its state and the model's stance-pinned coordinates."""

    def __init__(self, params):
        import mujoco
        self.mj = mujoco
        self.m = mujoco.MjModel.from_xml_string(floating_mjcf(params))
        self.d = mujoco.MjData(self.m)
        self.scratch = mujoco.MjData(self.m)
        m = self.m
        jq = {m.joint(i).name: int(m.jnt_qposadr[i]) for i in range(m.njnt)}
        jv = {m.joint(i).name: int(m.jnt_dofadr[i]) for i in range(m.njnt)}
        self.qadr, self.vadr = jq, jv
        self.act = {m.actuator(i).name: i for i in range(m.nu)}
        self.body = {n: m.body(n).id for n in ("torso", *(f"{leg}_{b}" for leg in LEGS for b in ("femur", "tibia", "foot")))}
        self.plate = {leg: m.geom(f"{leg}_plate").id for leg in LEGS}
        self.leg_length = params.tibia_length + params.femur_length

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
        mj, sd = self.mj, self.scratch
        sd.qpos[:] = qpos
        mj.mj_kinematics(self.m, sd)
        mir = stance == "right"
        R = sd.xmat[self.body[f"{stance}_tibia"]].reshape(3, 3)
        if mir:
            R = S_MIRROR @ R @ S_MIRROR
        q1, q2, q3 = zyx_angles(R)
        r = -1.0 if mir else 1.0  # rolls flip in the mirror
        aS, bS, kS = self._leg_angles(qpos, stance)
        aW, bW, kW = self._leg_angles(qpos, OTHER_LEG[stance])
        return np.array([q1, q2, q3, -kS, -bS, -r * aS, r * aW, bW, kW])

    def model_state(self, stance: str) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) of the model from MuJoCo's current state (qd by central differences).

        Args:
            stance: "left" or "right".
        Returns:
            (q (9,), qd (9,)).
        """
        mj, m, d = self.mj, self.m, self.d
        q = self.model_q(d.qpos, stance)
        plus, minus = d.qpos.copy(), d.qpos.copy()
        mj.mj_integratePos(m, plus, d.qvel, FD_EPS)
        mj.mj_integratePos(m, minus, d.qvel, -FD_EPS)
        dq = self.model_q(plus, stance) - self.model_q(minus, stance)
        dq[0] = (dq[0] + np.pi) % (2 * np.pi) - np.pi
        return q, dq / (2 * FD_EPS)

    def _qpos_of(self, q, frame: Frame, model, heading: float) -> np.ndarray:
        """MuJoCo positions that put the robot at the model's q in ``frame``, plates level with yaw
        ``heading`` (the stance plate, right for a mirrored frame, on the ground under the toe)."""
        mj = self.mj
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
        pelvis = frame.point(model.frame_position(q, "pelvis"))
        qpos[0:3] = pelvis
        quat = np.zeros(4)
        mj.mju_mat2Quat(quat, R_torso.ravel())
        qpos[3:7] = quat
        # the plates: level, yaw = heading, from each tibia's world orientation
        sd = self.scratch
        sd.qpos[:] = qpos
        mj.mj_kinematics(self.m, sd)
        for leg in LEGS:
            Rt = sd.xmat[self.body[f"{leg}_tibia"]].reshape(3, 3)
            c, dd, e = xyz_angles(Rt.T @ _rz(heading))
            qpos[a[f"{leg}_ankle_roll"]], qpos[a[f"{leg}_ankle_pitch"]], qpos[a[f"{leg}_ankle_yaw"]] = c, dd, e
        return qpos

    def set_state(self, q, qd, frame: Frame, model, heading: float):
        """Put MuJoCo in the model's state (q, qd) in ``frame`` (velocities by central differences
        of the same map, so the plates keep still).

        Args:
            q, qd: the model's state; frame: its world frame (mirrored: right stance);
            model: the BipedModel; heading: the plates' yaw (rad).
        """
        mj, m, d = self.mj, self.m, self.d
        qpos = self._qpos_of(q, frame, model, heading)
        plus = self._qpos_of(q + FD_EPS * qd, frame, model, heading)
        minus = self._qpos_of(q - FD_EPS * qd, frame, model, heading)
        qvel = np.zeros(m.nv)
        mj.mj_differentiatePos(m, qvel, 2 * FD_EPS, minus, plus)
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.ctrl[:] = 0.0
        mj.mj_forward(m, d)

    # --- contact ---------------------------------------------------------------------------------

    def plate_force(self, leg: str) -> float:
        """Normal force of the ground on a plate (N)."""
        mj, m, d = self.mj, self.m, self.d
        gid, total, f = self.plate[leg], 0.0, np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if gid in (c.geom1, c.geom2):
                mj.mj_contactForce(m, d, i, f)
                total += f[0]
        return float(total)

    # --- torques ---------------------------------------------------------------------------------

    def hold_swing_foot(self, stance: str):
        """Give the swing foot's joints the holding PD's D term, as joint damping (MuJoCo integrates
        it implicitly; the plate is light), and the stance foot's joints none. Called when the
        stance changes.

        Args:
            stance: "left" or "right".
        """
        for j in ("ankle_roll", "ankle_pitch", "ankle_yaw"):
            self.m.dof_damping[self.vadr[f"{OTHER_LEG[stance]}_{j}"]] = FOOT_HOLD_KD
            self.m.dof_damping[self.vadr[f"{stance}_{j}"]] = 0.0

    def apply(self, u, stance: str):
        """Motor commands from the model's u (7,: u3..u9) for ``stance`` (u3 saturated to keep the
        centre of pressure on the plate), and the swing foot's hold (level, yawed with its tibia;
        its D term is ``hold_swing_foot``'s damping)."""
        d, act = self.d, self.act
        swing = OTHER_LEG[stance]
        r = -1.0 if stance == "right" else 1.0
        d.ctrl[:] = 0.0
        # the plate carries a roll torque only while the centre of pressure stays on it: saturate u3
        # there (COP_MARGIN of the half-width), as a real ankle controller keeps the ZMP in the foot
        limit = COP_MARGIN * PLATE_HALF_M * self.plate_force(stance)
        d.ctrl[act[f"{stance}_ankle_roll"]] = -r * float(np.clip(u[0], -limit, limit))
        d.ctrl[act[f"{stance}_knee"]] = -u[1]
        d.ctrl[act[f"{stance}_hip_pitch"]] = -u[2]
        d.ctrl[act[f"{stance}_hip_roll"]] = -r * u[3]
        d.ctrl[act[f"{swing}_hip_roll"]] = r * u[4]
        d.ctrl[act[f"{swing}_hip_pitch"]] = u[5]
        d.ctrl[act[f"{swing}_knee"]] = u[6]
        # the swing foot: level, yawed with its tibia (no yaw torque)
        Rt = d.xmat[self.body[f"{swing}_tibia"]].reshape(3, 3)
        target = xyz_angles(Rt.T @ _rz(np.arctan2(Rt[1, 0], Rt[0, 0])))
        for j, tgt in zip(("ankle_roll", "ankle_pitch", "ankle_yaw"), target):
            err = (tgt - d.qpos[self.qadr[f"{swing}_{j}"]] + np.pi) % (2 * np.pi) - np.pi
            d.ctrl[act[f"{swing}_{j}"]] = FOOT_HOLD_KP * err


IMPACT_SETTLE_S = 0.005


class MujocoWalker:
    """Walks primitives in MuJoCo under the HZD controller of the model (module docstring).

    It has the interface of ``control.full_order.FullOrderModel`` that ``replay_full``,
    ``execute_full`` and the replanning supervisor use (``model``, ``initial_state``, ``stride``),
    so the same code runs a plan on either engine. MuJoCo's state carries on from stride to stride:
    ``stride`` continues from the state it returned last (or from ``initial_state``'s).

    Args:
        model: the controller's BipedModel (MuJoCo's plant is built from its parameters).
        exec_config: the ``ExecConfig`` (kp, kd, min_touchdown_progress).
        sample_every: simulation steps between CoM samples of the path.
        feedback: the event-based stride law (``control.event_feedback``) when
            ``exec_config.event_feedback`` is on: each stride's gait is adjusted from the measured z.
    """

    def __init__(self, model, exec_config, sample_every: int = 20, feedback=None):
        self.model = model
        self.fo = FullOrderModel.from_config(model, exec_config, feedback=feedback)
        self.kp, self.kd = exec_config.kp, exec_config.kd
        self.min_progress = exec_config.min_touchdown_progress
        self.plant = MujocoBiped(model.params)
        self.sample_every = sample_every
        self.impacts: list[tuple[np.ndarray, np.ndarray]] = []  # (measured qd, rigid map's qd+) per stride
        self._last = None

    @property
    def stance(self) -> str:
        """The current stance leg: "right" when the step's frame is mirrored."""
        return "right" if self.frame.mirrored else "left"

    def initial_state(self, gait, z, pose=(0.0, 0.0, 0.0)):
        """Start MuJoCo at the post-impact state that begins a plan (z, pose as a plan's root).

        Args:
            gait: the first primitive; z: (q1', theta') (rad/s); pose: (X, Y, Theta).
        Returns:
            The pre-impact WalkState (the model's) that the first ``stride`` continues from.
        """
        st = self.fo.initial_state(gait, z, tuple(pose))
        imp = impact(self.model, st.q, st.qd)
        self.frame = Frame(st.frame.point(imp.swing_toe), not st.frame.mirrored)
        self.q, self.qd = imp.q, imp.qd
        self.plant.set_state(self.q, self.qd, self.frame, self.model, self.frame.yaw(self.model.heading(self.q)))
        self._com_start = st.frame.point(self.model.com(st.q))
        self._last = st
        return st

    def _step(self, gait, outputs_gait, sign, path):
        """One step from the current post-impact state until touchdown, on ``gait``'s surface with
        the outputs of ``outputs_gait`` (``gait`` as the event-based law adjusted it, or ``gait``).

        Returns:
            (q, qd) pre-impact, in the step's coordinates, and the qd measured IMPACT_SETTLE_S
            into the step.
        """
        from ..control.closed_loop import compiled_closed_loop
        from ..control.codegen import FastCall
        mj, pl = self.plant.mj, self.plant
        surf = self.fo.surface(gait)
        out = StepOutputs.after_impact(outputs_gait, surf, self.q, self.qd, sign)
        f = FastCall(compiled_closed_loop(self.model, gait.degree)["closed_loop"])
        hc = 1.0
        f(np.zeros(18), out.path_params(), hc, self.kp, self.kd)
        earliest = surf.theta_plus + self.min_progress * (surf.theta_minus - surf.theta_plus)
        toe0 = None  # where the stance plate rests once the impact has settled
        swing = OTHER_LEG[self.stance]
        pl.hold_swing_foot(self.stance)
        dt = pl.m.opt.timestep
        settle = max(1, int(round(IMPACT_SETTLE_S / dt)))
        unloaded, n, settled = 0.0, 0, None
        while True:
            q, qd = pl.model_state(self.stance)
            if n == settle:
                settled = qd.copy()
                toe0 = pl.d.xpos[pl.body[f"{self.stance}_foot"]].copy()
            th = theta_of(q)
            if hc and th >= out.theta_c:
                hc = 0.0
                f(np.zeros(18), out.path_params(), hc, self.kp, self.kd)
            if th >= earliest and pl.plate_force(swing) > TOUCHDOWN_N:
                return q, qd, settled
            pl.apply(f(np.concatenate([q, qd]))[2], self.stance)
            t_before = pl.d.time
            mj.mj_step(pl.m, pl.d)
            if pl.d.warning[mj.mjtWarning.mjWARN_BADQACC].number:
                raise GaitFailure("integration", f"mujoco: the simulation became unstable at t = {t_before:.3f} s")
            n += 1
            if n % self.sample_every == 0:
                path.append(q)
            self._check_fall(toe0, n * dt)
            unloaded = unloaded + dt if pl.plate_force(self.stance) < 1e-6 else 0.0
            if unloaded > LIFT_S and n * dt > LIFT_S:
                raise GaitFailure("liftoff", f"mujoco: the stance foot lifted off the ground at t = {pl.d.time:.3f} s")

    def _check_fall(self, toe0, t_step):
        pl = self.plant
        hip_z = pl.d.xpos[pl.body["torso"]][2]
        if hip_z < FALL_HEIGHT_FRACTION * pl.leg_length:
            raise GaitFailure("fall", f"mujoco: the hips fell to {hip_z:.2f} m at t = {pl.d.time:.3f} s")
        slide = 0.0 if toe0 is None else float(np.linalg.norm(pl.d.xpos[pl.body[f"{self.stance}_foot"]][:2] - toe0[:2]))
        if slide > SLIP_M:
            raise GaitFailure("slip", f"mujoco: the stance foot slipped {slide * 1e3:.0f} mm at t = {pl.d.time:.3f} s")
        if t_step > STEP_TIMEOUT_S:
            raise GaitFailure("no_impact", f"mujoco: no touchdown within {STEP_TIMEOUT_S:g} s of a step (t = {pl.d.time:.3f} s)")

    def stride(self, gait, state, push=None) -> StrideOutcome:
        """Two steps (+beta, then -beta) of ``gait``, continuing MuJoCo's walk.

        Args:
            gait: the primitive's GaitParams.
            state: the WalkState this walker returned last (MuJoCo cannot jump to another state).
            push: must be None (pushes are not simulated in MuJoCo).
        Returns:
            StrideOutcome: the measured pre-impact state at the stride's end in model coordinates,
            z, CoM and heading at both ends, duration, and the CoM samples as one record per step.
        Raises:
            GaitFailure: a fall, named; ValueError: another state, or a push.
        """
        if state is not self._last:
            raise ValueError("MujocoWalker.stride continues MuJoCo's walk: pass the state it returned last")
        if push is not None:
            raise ValueError("pushes are not simulated in MuJoCo")
        t0, com_start = float(self.plant.d.time), self._com_start
        heading_start = self.frame.yaw(self.model.heading(self.q))
        predicted, records = self.qd.copy(), []
        adjusted = self.fo.feedback.adjust(gait, state.z) if self.fo.feedback is not None else gait
        for k, sign in enumerate((1.0, -1.0)):
            path = []
            q_pre, qd_pre, settled = self._step(gait, adjusted, sign, path)
            if k == 0:
                self.impacts.append((settled if settled is not None else np.full(9, np.nan), predicted))
            pre_frame = self.frame
            samples = np.array(path).reshape(-1, 9)
            records.append((pre_frame, StepRecord(np.zeros(len(samples)), samples, np.zeros_like(samples),
                                                  np.zeros((len(samples), 7)), np.zeros((len(samples), 3)),
                                                  float(self.plant.d.time), q_pre, qd_pre, True, None)))
            imp = impact(self.model, q_pre, qd_pre)
            self.frame = Frame(pre_frame.point(imp.swing_toe), not pre_frame.mirrored)
            self.q, self.qd = imp.q, imp.qd
        end = WalkState(q_pre, qd_pre, pre_frame)
        self._com_start = pre_frame.point(self.model.com(q_pre))
        self._last = end
        return StrideOutcome(end, end.z, com_start, self._com_start, heading_start,
                             pre_frame.yaw(self.model.heading(q_pre)), float(self.plant.d.time) - t0,
                             float("nan"), records)


def execute_mujoco(plan, env, walker: MujocoWalker, gaits):
    """Run a plan in MuJoCo and compare with its prediction (as ``execute_full``).

    Args:
        plan: the Plan; env: its Environment, or None; walker: the MujocoWalker;
        gaits: the library's gaits, indexed by primitive.
    Returns:
        Execution with mode "mujoco".
    """
    import dataclasses
    from .execute import execute_full
    return dataclasses.replace(execute_full(plan, env, walker, gaits), mode="mujoco")


@dataclass(frozen=True)
class MujocoStudy:
    """The report's MuJoCo section.

    z_star: R1's fixed point on the model; z_mujoco: (n, 2) z after each of R1's strides in MuJoCo
    from z*_1; stride_time_s: R1's mean stride time in MuJoCo; impact_error: (n,) max abs of the
    measured qd IMPACT_SETTLE_S after each stride's first touchdown minus the rigid map's qd+;
    open_loop: the Execution of the plan open loop in MuJoCo; replanned: (Execution, SupervisedWalk)
    under the replanning supervisor; wall_s: seconds.
    """

    z_star: np.ndarray
    z_mujoco: np.ndarray
    stride_time_s: float
    impact_error: np.ndarray
    open_loop: object
    replanned: tuple
    wall_s: float


def mujoco_study(model, gaits, z_star, exec_config, plan, env, supervisor_inputs, strides: int = 20,
                 feedback=None) -> MujocoStudy:
    """R1 in MuJoCo against its fixed point and the rigid impact map, and the plan open loop and
    under the replanning supervisor.

    Args:
        model: the controller's BipedModel; gaits: the library's gaits (R1 first); z_star: z*_1.
        exec_config: the ``ExecConfig``; plan: a found Plan; env: its Environment.
        supervisor_inputs: (awaf, spaces, planner_config) of the supervisor.
        strides: how many strides of R1.
        feedback: the event-based stride law, when ``exec_config.event_feedback`` is on.
    Returns:
        MujocoStudy (a fall of R1 ends its walk early; the z and impacts before it are kept).
    """
    import time
    from .robustness import supervise
    t0 = time.perf_counter()
    w = MujocoWalker(model, exec_config, feedback=feedback)
    state = w.initial_state(gaits[0], np.asarray(z_star, float), (0.0, 0.0, 0.0))
    z, durations = [], []
    for _ in range(strides):
        try:
            o = w.stride(gaits[0], state)
        except GaitFailure:
            break
        state = o.state
        z.append(o.z_next)
        durations.append(o.duration)
    impact_error = np.array([np.max(np.abs(a - b)) for a, b in w.impacts[:len(z)]])
    open_loop = execute_mujoco(plan, env, MujocoWalker(model, exec_config, feedback=feedback), gaits)
    walk = supervise(plan, env, MujocoWalker(model, exec_config, feedback=feedback), gaits, {}, exec_config,
                     *supervisor_inputs)
    replanned = walk.execution(plan, "mujoco+replan")
    return MujocoStudy(np.asarray(z_star, float), np.array(z).reshape(-1, 2),
                       float(np.mean(durations)) if durations else float("nan"), impact_error, open_loop,
                       (replanned, walk), time.perf_counter() - t0)
