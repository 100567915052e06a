"""The controller on MuJoCo's plant (experiments.mujoco_execute): the coordinate map, the torque
map, and a walk."""

import numpy as np
import pytest

from driftless.config import RunConfig
from driftless.control.full_order import Frame
from driftless.experiments.mujoco_execute import MujocoWalker, _rmy, _rx, _rz, xyz_angles, zyx_angles
from driftless.model.robot import BipedModel

pytest.importorskip("mujoco")


def test_euler_angle_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b, c = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        assert np.allclose(zyx_angles(_rz(a) @ _rmy(b) @ _rx(c)), (a, b, c))
        assert np.allclose(xyz_angles(_rx(a) @ _rmy(b) @ _rz(c)), (a, b, c))


@pytest.fixture(scope="module")
def walker():
    from driftless.gaits import load_library
    lib = load_library()
    model = BipedModel(lib.robot)
    return MujocoWalker(model, RunConfig.load().execute), lib


def _random_state(walker, rng, mirrored):
    w, lib = walker
    surf = w.fo.surface(lib.gaits[0])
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
        w.plant.set_state(q, qd, frame, w.model, 0.4)
        q2, qd2 = w.plant.model_state(stance)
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
    w.plant.set_state(q, qd, frame, w.model, 0.0)
    u = rng.uniform(-20, 20, 7)
    u[0] = 0.0  # u3 is saturated by the plate's load (tested below)
    w.plant.apply(u, stance)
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
    state = w.initial_state(g, np.array(rep.z_star), (0.0, 0.0, 0.0))
    out = []
    for _ in range(5):
        o = w.stride(g, state)
        out.append(o)
        state = o.state
    z = np.array([o.z_next for o in out])
    assert np.max(np.abs(z - rep.z_star)) < 0.06
    dq1 = [o.dq1 for o in out]
    assert abs(sum(dq1)) < 0.15 and all(abs(x) < 0.05 for x in dq1[1:]), dq1  # the start settles in stride 1
    dist = np.linalg.norm(out[-1].com_end[:2] - out[0].com_start[:2])
    assert abs(dist - 5 * 2 * rep.step_length_m) < 0.15 * dist
    with pytest.raises(ValueError):
        w.stride(g, out[0].state)  # MuJoCo carries on from its own state only


def test_stance_roll_torque_keeps_the_centre_of_pressure_on_the_plate(walker):
    from driftless.experiments.mujoco_execute import COP_MARGIN
    from driftless.model.mjcf import PLATE_HALF_M
    w, lib = walker
    state = w.initial_state(lib.gaits[0], np.array(lib.reports[0].z_star), (0.0, 0.0, 0.0))
    pl = w.plant
    for _ in range(20):
        pl.mj.mj_step(pl.m, pl.d)  # let the stance plate load
    force = pl.plate_force(w.stance)
    assert force > 100
    for u3 in (-500.0, -5.0, 5.0, 500.0):
        pl.apply(np.array([u3, 0, 0, 0, 0, 0, 0]), w.stance)
        tau = abs(pl.d.ctrl[pl.act[f"{w.stance}_ankle_roll"]])
        assert tau <= COP_MARGIN * PLATE_HALF_M * force + 1e-9
        assert np.isclose(tau, min(abs(u3), COP_MARGIN * PLATE_HALF_M * force))
    assert state is not None
