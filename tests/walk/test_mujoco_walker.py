"""The controller on MuJoCo's plant (walk.mujoco_walker, walk.mujoco_plant): the coordinate map,
the torque map, and a walk."""

import numpy as np
import pytest

from driftless.model.mirror import zyx_euler
from driftless.walk import Frame, MujocoConfig, WalkerSpec
from driftless.walk.mujoco_plant import _rmy, _rx, _rz, xyz_angles

pytest.importorskip("mujoco")
CFG = MujocoConfig()


def test_euler_angle_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b, c = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        assert np.allclose(zyx_euler(_rz(a) @ _rmy(b) @ _rx(c)), (a, b, c))
        assert np.allclose(xyz_angles(_rx(a) @ _rmy(b) @ _rz(c)), (a, b, c))


@pytest.fixture(scope="module")
def walker():
    from driftless.gaits import load_library
    lib = load_library()
    return WalkerSpec(lib.robot, engine="mujoco").build(), lib


def _random_state(walker, rng, mirrored):
    w, lib = walker
    surf = w.law.surface(lib.gaits[0])
    q = surf.q_plus + rng.uniform(-0.1, 0.1, 9)
    qd = rng.uniform(-1, 1, 9)
    return q, qd, Frame(np.array([0.3, -0.2, 0.0]), mirrored)


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_state_map_round_trip_and_plates(walker, mirrored):
    """model -> MuJoCo -> model gives the state back; the stance plate rests level on the ground
    under the model's toe."""
    w, _ = walker
    rng = np.random.default_rng(1 + mirrored)
    stance = "right" if mirrored else "left"
    for _ in range(5):
        q, qd, frame = _random_state(walker, rng, mirrored)
        w.plant.set_state(q, qd, frame, w.kin, 0.4, CFG.fd_step)
        q2, qd2 = w.plant.model_state(stance, CFG.fd_step)
        assert np.allclose(q2, q, atol=1e-10) and np.allclose(qd2, qd, atol=1e-6)
        d, b = w.plant.d, w.plant.body
        foot = b[f"{stance}_foot"]
        assert np.allclose(d.xpos[foot], frame.p, atol=1e-10)
        assert np.allclose(d.xmat[foot].reshape(3, 3), _rz(0.4), atol=1e-10)  # level, yawed 0.4 rad
        assert np.allclose(d.cvel[foot], 0, atol=1e-6)  # the stance plate keeps still


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_torque_map_does_the_models_work(walker, mirrored):
    """The motor commands do the same power on MuJoCo's joints as u on the model's q3..q9."""
    w, _ = walker
    rng = np.random.default_rng(7)
    stance = "right" if mirrored else "left"
    swing = "left" if mirrored else "right"
    q, qd, frame = _random_state(walker, rng, mirrored)
    w.plant.set_state(q, qd, frame, w.kin, 0.0, CFG.fd_step)
    u = rng.uniform(-20, 20, 7)
    u[0] = 0.0  # u3 is saturated by the plate's load (tested below)
    w.plant.apply(u, stance, CFG.cop_margin, CFG.foot_hold_kp)
    pl = w.plant
    model_joints = [f"{stance}_ankle_roll", f"{stance}_knee", f"{stance}_hip_pitch", f"{stance}_hip_roll",
                    f"{swing}_hip_roll", f"{swing}_hip_pitch", f"{swing}_knee"]
    power = sum(pl.d.ctrl[pl.act[j]] * pl.d.qvel[pl.vadr[j]] for j in model_joints)
    assert np.isclose(power, u @ qd[2:], rtol=1e-6, atol=1e-6)
    assert pl.d.ctrl[pl.act[f"{stance}_ankle_pitch"]] == 0 and pl.d.ctrl[pl.act[f"{stance}_ankle_yaw"]] == 0


def test_r1_walks_five_strides_in_mujoco(walker):
    """R1 from its fixed point: five strides on MuJoCo's plant without a fall, z near z*_1, the
    heading kept, about five strides' length covered."""
    w, lib = walker
    g, rep = lib.gaits[0], lib.reports[0]
    w.reset(g, np.array(rep.z_star), (0.0, 0.0, 0.0))
    out = [w.stride(g) for _ in range(5)]
    z = np.array([o.z_next for o in out])
    assert np.max(np.abs(z - rep.z_star)) < 0.06
    dq1 = [o.dq1 for o in out]
    assert abs(sum(dq1)) < 0.15 and all(abs(x) < 0.05 for x in dq1[1:]), dq1  # the start settles in stride 1
    dist = np.linalg.norm(out[-1].com_end[:2] - out[0].com_start[:2])
    assert abs(dist - 5 * 2 * rep.step_length_m) < 0.15 * dist
    # soft contact: 5 ms after a touchdown the measured velocities differ from the rigid map's by
    # about 0.6 rad/s (measured 0.54 to 0.68 on the orbit), not by nothing and not by a fall's
    assert all(0.01 < o.impact_error < 1.5 and np.isfinite(o.max_abs_y) for o in out[1:])


def test_stance_roll_torque_keeps_the_centre_of_pressure_on_the_plate(walker):
    import mujoco

    from driftless.model.mjcf import PLATE_HALF_M
    w, lib = walker
    state = w.reset(lib.gaits[0], np.array(lib.reports[0].z_star), (0.0, 0.0, 0.0))
    pl = w.plant
    for _ in range(20):
        mujoco.mj_step(pl.m, pl.d)  # let the stance plate load
    force = pl.plate_force(w.stance)
    assert force > 100
    for u3 in (-500.0, -5.0, 5.0, 500.0):
        applied = pl.apply(np.array([u3, 0, 0, 0, 0, 0, 0]), w.stance, CFG.cop_margin, CFG.foot_hold_kp)
        tau = abs(pl.d.ctrl[pl.act[f"{w.stance}_ankle_roll"]])
        assert tau <= CFG.cop_margin * PLATE_HALF_M * force + 1e-9
        assert np.isclose(tau, min(abs(u3), CFG.cop_margin * PLATE_HALF_M * force)) and abs(applied[0]) == tau
    assert state is not None
