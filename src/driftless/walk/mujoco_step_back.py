"""A step back in MuJoCo (``control.step_back``; docs/push_recovery.md): the plan's catch and
double support run on MuJoCo's plant by a loop in Python over its simulation steps; the re-step
goes back to the C loop (``mujoco_loop``) as an HZD step.

Every ``StepBackConfig.period_s`` the loop measures the model's (q, qd) from MuJoCo's state
(``MujocoBiped.model_state``) and asks the contact QP on the controller's model for the torques
(``walk.step_back.tracking_torques``, as on our model), clipped to the motors, u3 to the plate
on the stance plate's measured load, and applied through the same motor map as the C loop's.
In the catch the swing plate is held level by its PD, as in a step, and a plate still in the air
once the planned catch is due (the plan lands it at rest, so it can hover a millimetre above the
ground) is aimed down at ``soft_ms``; once it carries more than ``[mujoco] touchdown_n`` (after
half the planned catch) it is the rear foot of double support, and its three ankle joints get no
torque and no damping, so that it bears on the ground like the model's point toe. MuJoCo's
contact takes the landing. A plate that lands before the planned catch's end and bounces off for
``lift_s`` (the plan gives it no force before its double support) is in the air again: held level
and aimed down as before.

Falls are MuJoCo's: hips below ``fall_height_fraction`` of the leg ("fall"), a stance plate that
slides more than ``slip_m`` from where it rested or a rear plate from where it landed ("slip"),
a stance plate that carries no load for ``lift_s`` ("liftoff"), an unstable simulation; and the
step back's: no torques within the limits, a swing plate that does not come down within 0.1 s of
the planned catch, or a rear plate that unloads for ``lift_s`` before the release ("step_back").
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..control.contact_qp import ContactTerms
from ..control.step_back import StepBackConfig, StepBackPlan
from ..errors import GaitFailure
from ..model.robot import BipedModel
from .mujoco_loop import Loop, Samples
from .mujoco_plant import OTHER_LEG, MujocoBiped, level_angles
from .settings import MujocoConfig
from .step_back import tracking_torques


def _apply(plant: MujocoBiped, L: Loop, u, stance: int, hold_swing: bool, foot_hold_kp: float):
    """The model's torques u (u3..u9, N m) on MuJoCo's motors (the C loop's map for ``stance``);
    the swing plate held level under its tibia's heading, or, on the ground, left free."""
    d = plant.d
    d.ctrl[:] = 0.0
    for k in range(7):
        d.ctrl[L.act[7 * stance + k]] = L.act_sign[7 * stance + k] * u[k]
    if hold_swing:
        sw = 1 - stance
        Rt = d.xmat[L.tibia[sw]].reshape(3, 3)
        target = level_angles(Rt, np.arctan2(Rt[1, 0], Rt[0, 0]))
        for j in range(3):
            err = (target[j] - d.qpos[L.hold_qadr[3 * sw + j]] + np.pi) % (2 * np.pi) - np.pi
            d.ctrl[L.hold_act[3 * sw + j]] = foot_hold_kp * err


def _free_rear_foot(plant: MujocoBiped, swing: str):
    """No damping on the rear (swing) plate's joints: on the ground it bears like a point toe."""
    for j in ("ankle_roll", "ankle_pitch", "ankle_yaw"):
        plant.m.dof_damping[plant.vadr[f"{swing}_{j}"]] = 0.0


def _sample(samples: Samples, L: Loop, t: float, q, qd, u, grf, y):
    """One row of the step's samples, written where the C loop writes its own; its y is the
    tracking error q_a - q_a,plan (the C loop's is the outputs'), its ground force that of the
    last simulation step's contacts."""
    k = L.n_samples
    if k >= L.cap:
        return
    A = samples.arrays
    A["t"][k, 0], A["q"][k], A["qd"][k], A["u"][k], A["grf"][k] = t, q, qd, u, grf
    A["y"][k] = y
    L.n_samples = k + 1


def run_catch_mujoco(plant: MujocoBiped, L: Loop, samples: Samples, controller: BipedModel, plan: StepBackPlan,
                     config: StepBackConfig, mj: MujocoConfig, max_cop: float, max_torque: float):
    """The plan's catch and double support in MuJoCo, from its present state (the push's).

    Args:
        plant: MuJoCo's plant; L: the C loop's structure (its motor map, stance, the stance
            plate's rest point ``toe0``); samples: the step's sample buffers;
        controller: the controller's model (the QP's); plan: the step back;
        config: the step back's settings; mj: ``[mujoco]`` (the touchdown force, foot hold and
            fall rules, the state's differences); max_cop: the plate's lateral CoP (m);
        max_torque: the motors' limit (N m).
    Returns:
        (q, qd) measured at the release (model coordinates).
    Raises:
        GaitFailure: a fall (module docstring).
    """
    m, d, c = plant.m, plant.d, config
    st = L.stance
    stance = "right" if st else "left"
    swing = OTHER_LEG[stance]
    per = max(1, int(round(c.period_s / m.opt.timestep)))
    torso, foot = plant.body["torso"], plant.body[f"{stance}_foot"]
    rest = np.array(L.toe0) if L.settled else d.xpos[foot][:2].copy()
    hold, rear_at, t, k = None, None, 0.0, 0
    unloaded = {stance: 0.0, swing: 0.0}  # how long each plate has carried no load (s)
    t0 = float(d.time)
    while t < plan.release_s - 1e-12:
        q, qd = plant.model_state(stance, mj.fd_step)
        here = ContactTerms.at(controller, q, qd)
        drop = c.soft_ms * max(0.0, t - plan.durations[0]) if hold is None else 0.0  # a plate that hovers
        u, qr = tracking_torques(controller, here, plan, t, q, qd, hold, max_cop, max_torque, c, t0 + t, drop)
        u = np.clip(u, -max_torque, max_torque)
        lim = min(max_cop * plant.plate_force(stance), max_torque)  # the plate, on the measured load
        u[0] = min(max(u[0], -lim), lim)
        if hold is None and t > 0.5 * plan.durations[0] and plant.plate_force(swing) > mj.touchdown_n:
            hold, rear_at = np.array([here.p[0], here.p[1], 0.0]), d.xpos[plant.body[f"{swing}_foot"]][:2].copy()
            _free_rear_foot(plant, swing)
        elif hold is None and t > plan.durations[0] + 0.1:
            raise GaitFailure("step_back", f"mujoco: the swing foot did not come down by t = {t0 + t:.3f} s",
                              at=t0 + t)
        if k % max(1, mj.sample_every // per) == 0:
            _sample(samples, L, t0 + t, q, qd, u, plant.ground_force(stance), q[2:] - qr[2:])
        for _ in range(per):
            _apply(plant, L, u, st, hold is None, mj.foot_hold_kp)
            mujoco.mj_step(m, d)
            if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                raise GaitFailure("integration", f"mujoco: the simulation became unstable at t = {d.time:.3f} s")
        t, k = t + per * m.opt.timestep, k + 1
        _check(plant, mj, torso, foot, rest, t0 + t)
        for leg in (stance, swing) if hold is not None else (stance,):
            unloaded[leg] = unloaded[leg] + per * m.opt.timestep if plant.plate_force(leg) < 1e-6 else 0.0
        if hold is not None and unloaded[swing] > mj.lift_s and t - unloaded[swing] < plan.durations[0]:
            # landed before the planned catch's end and bounced off (the plan gives the rear toe no
            # force before its double support): not yet a landing; held level and aimed down again
            hold, unloaded[swing] = None, 0.0
            plant.hold_swing_foot(stance, mj.foot_hold_kd)
        if unloaded[stance] > mj.lift_s:
            raise GaitFailure("liftoff", f"mujoco: the stance foot lifted off the ground in the step back at t = "
                              f"{d.time:.3f} s")
        if hold is not None:
            if np.hypot(*(d.xpos[plant.body[f"{swing}_foot"]][:2] - rear_at)) > mj.slip_m:
                raise GaitFailure("slip", f"mujoco: the rear foot slipped in the step back at t = {d.time:.3f} s")
            if unloaded[swing] > mj.lift_s:
                raise GaitFailure("step_back", f"mujoco: the rear foot lifted off before the release at t = "
                                  f"{d.time:.3f} s")
    if hold is None:
        raise GaitFailure("step_back", f"mujoco: the swing foot did not come down by the release (t = {d.time:.3f} s)")
    return plant.model_state(stance, mj.fd_step)


def _check(plant: MujocoBiped, mj: MujocoConfig, torso: int, foot: int, rest: np.ndarray, t: float):
    """MuJoCo's falls in the step back's loop: the hips' height, the stance plate's slide."""
    d = plant.d
    if d.xpos[torso][2] < mj.fall_height_fraction * plant.leg_length:
        raise GaitFailure("fall", f"mujoco: the hips fell to {d.xpos[torso][2]:.2f} m at t = {t:.3f} s")
    if np.hypot(*(d.xpos[foot][:2] - rest)) > mj.slip_m:
        raise GaitFailure("slip", f"mujoco: the stance foot slipped in the step back at t = {t:.3f} s")
