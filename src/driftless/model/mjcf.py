"""MJCF (MuJoCo) descriptions of the biped (``driftless mjcf``; docs/mujoco.md).

Two builders from the same physical parameters as the URDF (``chain.py``):

- ``pinned_mjcf``: the 9-DoF chain rooted at the stance toe, exactly as ``urdf`` roots it (the
  three toe joints q1 yaw, q2 pitch, q3 roll in the stance tibia's body, in that order), no
  contact. Its MuJoCo mass matrix is Pinocchio's: the check that both engines see the same bodies.
- ``floating_mjcf``: the robot MuJoCo simulates. The torso (pelvis and torso, rigid) has a free
  joint; each leg hangs from it: hip roll (x) and hip pitch (-y) to the femur, knee (-y) to the
  tibia, and at the toe a foot: a light square plate under three joints, roll (x, actuated: the
  model's u3 when the leg is the stance leg), pitch (-y) and yaw (z). On the ground the plate
  realises the model's contact: q1 and q2 are free joints (no torque), the roll torque is taken by
  the plate (its half-width exceeds the library's largest CoP offset), the toe point (the joints'
  axes meet at the plate's sole) stays where the model pins it. In swing the foot's three joints
  are held by PD (``[mujoco] foot_hold_kp``/``_kd``) so the plate stays level and lands flat; a real robot
  does the same with its ankle actuators or a brake.

Body masses, CoMs and inertias are the URDF's; the plates add ``2 * PLATE_MASS_KG``. Only the
plates touch the ground. Contact and solver settings are in ``CONTACT`` (reasons in docs/mujoco.md).
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from .chain import build_chain
from .params import RobotParams

PLATE_HALF_M = 0.06  # the foot: > 0.048 m, the library's largest CoP offset; bounds [gaits] max_cop_m
PLATE_THICKNESS_M = 0.01
PLATE_MASS_KG = 0.1
TORQUE_LIMIT_NM = 150.0  # every joint motor (the library's peak is ~30 N m)
FOOT_HOLD_LIMIT_NM = 20.0  # the swing foot's pitch and yaw holding motors
TIMESTEP_S = 0.0005
CONTACT = {
    "solref": "0.002 1",  # 2 ms time constant (4 timesteps), critically damped: stiff, no bounce
    "solimp": "0.95 0.99 0.0005",  # hard impedance, reached within 0.5 mm of penetration
    "friction": "1.0 0.005 0.0001",
}
LEGS = {"left": 1.0, "right": -1.0}  # y side of the hip


def _v(t) -> str:
    return " ".join(repr(float(x)) for x in t)


def _inertial(body, indent: str) -> str:
    return (f'{indent}<inertial pos="{_v(body.com)}" mass="{body.mass!r}" diaginertia="{_v(body.inertia)}"/>')


def pinned_mjcf(params: RobotParams, name: str = "driftless_biped_pinned") -> str:
    """The pinned 9-DoF chain (left stance) as MJCF: bodies, joints and frames as in ``urdf``.

    Massless links of the chain are merged into the next body with mass (MuJoCo composes the joints
    of one body in order), which is exact: their joints share the body's origin.

    Args:
        params: the robot.
        name: the model's name.
    Returns:
        The MJCF text (no ground, no contact, no actuators; gravity -z).
    """
    ch = build_chain(params, 1)
    out = [f"<mujoco model={quoteattr(name)}>", '  <compiler angle="radian"/>',
           f'  <option gravity="0 0 {-ch.gravity!r}" timestep="{TIMESTEP_S!r}" integrator="implicitfast"/>',
           "  <worldbody>"]
    depth, pending, pos = 2, [], (0.0, 0.0, 0.0)
    for j in ch.joints:
        if not pending:
            pos = j.origin
        elif any(j.origin):
            raise ValueError(f"joint {j.name}: a second joint of a merged body must sit at its origin")
        pending.append(j)
        if j.body is None:
            continue
        ind = "  " * depth
        out.append(f'{ind}<body name="{j.child}" pos="{_v(pos)}">')
        out += [f'{ind}  <joint name="{p.name}" type="hinge" axis="{_v(p.axis)}"/>' for p in pending]
        out.append(_inertial(j.body, ind + "  "))
        depth, pending = depth + 1, []
    out += ["  " * d + "</body>" for d in range(depth - 1, 1, -1)]
    out += ["  </worldbody>", "</mujoco>"]
    return "\n".join(out) + "\n"


def floating_mjcf(params: RobotParams, name: str = "driftless_biped") -> str:
    """The free-floating biped on the ground, with its foot plates and motors (module docstring).

    Args:
        params: the robot.
        name: the model's name.
    Returns:
        The MJCF text: ground, gravity, contact and solver settings, 2 x 6 joint motors.
    """
    p = params
    lt, lf, w, h = p.tibia_length, p.femur_length, p.hip_width, p.torso_com_height
    ct, cf = p.tibia_com_fraction, p.femur_com_fraction
    a = PLATE_HALF_M
    plate_i = PLATE_MASS_KG / 12 * (2 * a) ** 2
    plate_iz = PLATE_MASS_KG / 6 * (2 * a) ** 2
    c = CONTACT
    out = [f"<mujoco model={quoteattr(name)}>",
           '  <compiler angle="radian" autolimits="true"/>',
           f'  <option gravity="0 0 {-p.gravity!r}" timestep="{TIMESTEP_S!r}" integrator="implicitfast" '
           'solver="Newton" cone="elliptic" impratio="10" iterations="100" tolerance="1e-10"/>',
           "  <default>",
           '    <joint damping="0" armature="0" limited="false"/>',
           '    <geom contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.6 1"/>',
           f'    <motor ctrlrange="{-TORQUE_LIMIT_NM!r} {TORQUE_LIMIT_NM!r}"/>',
           "  </default>",
           "  <worldbody>",
           '    <light pos="0 0 4" dir="0 0 -1"/>',
           f'    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1" condim="3" '
           f'friction="{c["friction"]}" solref="{c["solref"]}" solimp="{c["solimp"]}" rgba="0.85 0.85 0.85 1"/>',
           f'    <body name="torso" pos="0 0 {lt + lf!r}">',
           '      <freejoint name="root"/>',
           f'      <inertial pos="0 0 {h!r}" mass="{p.torso_mass!r}" diaginertia="{_v(p.torso_inertia)}"/>',
           f'      <geom type="capsule" fromto="0 0 0 0 0 {2 * h!r}" size="0.05"/>',
           f'      <geom type="capsule" fromto="0 {-w / 2!r} 0 0 {w / 2!r} 0" size="0.03"/>']
    for leg, s in LEGS.items():
        rgba = "0.12 0.47 0.71 1" if s > 0 else "1.0 0.5 0.05 1"
        out += [f'      <body name="{leg}_femur" pos="0 {s * w / 2!r} 0">',
                f'        <joint name="{leg}_hip_roll" axis="1 0 0"/>',
                f'        <joint name="{leg}_hip_pitch" axis="0 -1 0"/>',
                f'        <inertial pos="0 0 {-lf * cf!r}" mass="{p.femur_mass!r}" diaginertia="{_v(p.femur_inertia)}"/>',
                f'        <geom type="capsule" fromto="0 0 0 0 0 {-lf!r}" size="0.025" rgba="{rgba}"/>',
                f'        <body name="{leg}_tibia" pos="0 0 {-lf!r}">',
                f'          <joint name="{leg}_knee" axis="0 -1 0"/>',
                f'          <inertial pos="0 0 {-lt * ct!r}" mass="{p.tibia_mass!r}" diaginertia="{_v(p.tibia_inertia)}"/>',
                f'          <geom type="capsule" fromto="0 0 0 0 0 {-lt!r}" size="0.025" rgba="{rgba}"/>',
                f'          <body name="{leg}_foot" pos="0 0 {-lt!r}">',
                f'            <joint name="{leg}_ankle_roll" axis="1 0 0"/>',
                f'            <joint name="{leg}_ankle_pitch" axis="0 -1 0"/>',
                f'            <joint name="{leg}_ankle_yaw" axis="0 0 1"/>',
                f'            <inertial pos="0 0 {PLATE_THICKNESS_M / 2!r}" mass="{PLATE_MASS_KG!r}" '
                f'diaginertia="{plate_i!r} {plate_i!r} {plate_iz!r}"/>',
                f'            <geom name="{leg}_plate" type="box" size="{a!r} {a!r} {PLATE_THICKNESS_M / 2!r}" '
                f'pos="0 0 {PLATE_THICKNESS_M / 2!r}" contype="1" conaffinity="0" condim="3" '
                f'friction="{c["friction"]}" solref="{c["solref"]}" solimp="{c["solimp"]}" rgba="{rgba}"/>',
                f'            <site name="{leg}_toe" pos="0 0 0" size="0.01"/>',
                "          </body>", "        </body>", "      </body>"]
    out += ["    </body>", "  </worldbody>", "  <actuator>"]
    for leg in LEGS:
        for joint in ("hip_roll", "hip_pitch", "knee", "ankle_roll"):
            out.append(f'    <motor name="{leg}_{joint}" joint="{leg}_{joint}"/>')
        for joint in ("ankle_pitch", "ankle_yaw"):
            out.append(f'    <motor name="{leg}_{joint}" joint="{leg}_{joint}" '
                       f'ctrlrange="{-FOOT_HOLD_LIMIT_NM!r} {FOOT_HOLD_LIMIT_NM!r}"/>')
    out += ["  </actuator>", "</mujoco>"]
    return "\n".join(out) + "\n"
