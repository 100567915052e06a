"""The walkers' settings: the closed loop (``[execute]``) and the MuJoCo loop (``[mujoco]``).

Each field declares its range (``schema.bounded``); ``RunConfig`` reads the tables.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model.mjcf import PLATE_HALF_M, TORQUE_LIMIT_NM
from ..schema import Section, bounded


@dataclass(frozen=True)
class ExecConfig(Section):
    """The closed loop a walker runs: PD gains on the outputs (kp in 1/s^2, kd in 1/s), the
    integrator tolerances (DOP853; the defaults give a stride within 6e-11 in z of an rtol 1e-12
    run), the friction coefficient mu_s, the CoM samples per phase recorded for paths, and the
    least progress in theta (fraction of the step) at which a swing-toe touchdown is an impact (a
    shorter step), not a fall, and the stance foot's largest lateral centre of pressure |u3| / F_z
    on our model (m; u3 is clipped there, ``control.closed_loop.foot_limited``; at most the MJCF
    plate's half-width, the foot the robot has), and the motors' limit on every torque in both
    engines (N m; ``control.closed_loop.motor_limited``, and MuJoCo's loop; at most the MJCF
    motors' 150 N m, the motors the robot has)."""

    kp: float = bounded(100.0, 0.0, 1e4)
    kd: float = bounded(20.0, 0.0, 1e3)
    rtol: float = bounded(5e-10, 1e-13, 1e-3)
    atol: float = bounded(5e-11, 1e-14, 1e-3)
    friction: float = bounded(0.7, 0.0, 2.0, lo_open=True)
    samples_per_phase: int = bounded(8, 1, 1000)
    min_touchdown_progress: float = bounded(0.5, 0.0, 1.0)  # a touchdown before this fraction of the step is a fall
    max_cop_m: float = bounded(PLATE_HALF_M, 0.0, PLATE_HALF_M, lo_open=True)
    max_torque_nm: float = bounded(TORQUE_LIMIT_NM, 0.0, TORQUE_LIMIT_NM, lo_open=True)


@dataclass(frozen=True)
class MujocoConfig(Section):
    """The controller's loop on MuJoCo's plant (``walk.mujoco_walker``, docs/mujoco.md).

    touchdown_n: the swing plate's normal force that ends a step (N). cop_margin: the stance
    ankle-roll torque keeps the centre of pressure within this fraction of the plate's half-width.
    foot_hold_kp (N m/rad), foot_hold_kd (N m s/rad, as joint damping, integrated implicitly): the
    swing foot's holding PD (the plate, 1.2e-4 kg m^2 in roll, at about 130 rad/s).
    impact_settle_s: when the post-impact velocity is measured against the rigid impact map.
    Falls: hips below fall_height_fraction of the leg; a stance plate that slides more than
    slip_m once the impact has settled; a stance plate without load for lift_s; no touchdown
    within step_timeout_s of a step. sample_every: simulation steps between recorded samples.
    push_steps: simulation steps a push's force acts over (its impulse is spread evenly).
    react_after_s: a push within this long of the step's touchdown is reacted to only then (s):
    after a touchdown the stance plate bounces (its load falls below a tenth of the weight from
    about 10 to 23 ms after it and lands again at about 25 ms), and a state measured within it is
    not one the controller's model, pinned at its toe, can predict from.
    push_load_gate_n: from the reaction to a push until the pushed step's touchdown, while the
    stance plate carries F less than this (N), every torque but the ankle roll's (clipped by the
    load already) is scaled by F / push_load_gate_n; 0: off. A push's force can unload the plate
    (the ground cannot pull), and torques on a leg the ground does not hold spin that leg rather
    than the body (docs/push_recovery.md, "A pushed plate's load").
    fd_step: the step of the central differences of the coordinate map that give qd (the map is
    smooth; error ~1e-12).
    """

    touchdown_n: float = bounded(5.0, 0.0, 1e4, lo_open=True)
    cop_margin: float = bounded(0.9, 0.0, 1.0)
    foot_hold_kp: float = bounded(2.0, 0.0, 1e4)
    foot_hold_kd: float = bounded(0.02, 0.0, 1e3)
    impact_settle_s: float = bounded(0.005, 0.0, 1.0)
    fall_height_fraction: float = bounded(0.6, 0.0, 1.0)
    slip_m: float = bounded(0.02, 0.0, 10.0, lo_open=True)
    lift_s: float = bounded(0.02, 0.0, 10.0, lo_open=True)
    step_timeout_s: float = bounded(2.0, 0.0, 100.0, lo_open=True)
    sample_every: int = bounded(20, 1, 100_000)
    push_steps: int = bounded(1, 1, 10_000)
    react_after_s: float = bounded(0.08, 0.0, 1.0)
    push_load_gate_n: float = bounded(100.0, 0.0, 1e4)
    fd_step: float = bounded(1e-7, 1e-12, 1e-3)
