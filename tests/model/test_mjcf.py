"""The MJCF descriptions (model.mjcf): they load in MuJoCo and carry the URDF's bodies exactly."""

import numpy as np
import pytest

from driftless.model.mjcf import PLATE_HALF_M, PLATE_MASS_KG, floating_mjcf, pinned_mjcf
from driftless.model.params import RobotParams
from driftless.model.robot import BipedModel

mujoco = pytest.importorskip("mujoco")


@pytest.fixture(scope="module", params=[RobotParams(), RobotParams(femur_length=0.45, tibia_mass=3.6, hip_width=0.22)],
                ids=["default", "other"])
def robot(request):
    return request.param


def test_pinned_chain_mass_matrix_and_bias_equal_pinocchio(robot):
    """Rooted at the stance toe as urdf roots it, MuJoCo's M(q) and bias forces are Pinocchio's."""
    m = mujoco.MjModel.from_xml_string(pinned_mjcf(robot))
    d = mujoco.MjData(m)
    bm = BipedModel(robot)
    rng = np.random.default_rng(3)
    assert m.nv == 9
    for _ in range(10):
        q, v = rng.uniform(-1.2, 1.2, 9), rng.uniform(-2, 2, 9)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        M = np.zeros((9, 9))
        mujoco.mj_fullM(m, d, M)
        assert np.max(np.abs(M - bm.mass_matrix(q))) < 1e-8
        assert np.max(np.abs(d.qfrc_bias - bm.nonlinear_effects(q, v))) < 1e-8


def test_floating_model_bodies_masses_inertias(robot):
    m = mujoco.MjModel.from_xml_string(floating_mjcf(robot))
    assert m.nq == 7 + 12 and m.nv == 6 + 12 and m.nu == 12
    total = float(np.sum(m.body_mass))
    assert abs(total - robot.total_mass) < 0.5 and np.isclose(total, robot.total_mass + 2 * PLATE_MASS_KG)
    p = robot
    for leg in ("left", "right"):
        for name, mass, inertia, com in ((f"{leg}_femur", p.femur_mass, p.femur_inertia, -p.femur_length * p.femur_com_fraction),
                                         (f"{leg}_tibia", p.tibia_mass, p.tibia_inertia, -p.tibia_length * p.tibia_com_fraction)):
            b = m.body(name)
            assert np.isclose(b.mass[0], mass) and np.allclose(b.inertia, inertia) and np.allclose(b.ipos, [0, 0, com])
    t = m.body("torso")
    assert np.isclose(t.mass[0], p.torso_mass) and np.allclose(t.inertia, p.torso_inertia)
    assert np.allclose(t.ipos, [0, 0, p.torso_com_height])
    # only the plates touch the ground, and they are wider than twice the library's CoP offset
    touching = {m.geom(i).name for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]}
    assert touching == {"floor", "left_plate", "right_plate"}
    assert PLATE_HALF_M > 0.048
    assert m.opt.timestep <= 1e-3 and m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON


def test_floating_model_in_free_flight_falls_with_g(robot):
    """Zero torques, no contact: the CoM falls as semi-implicit Euler integrates g (no hidden forces);
    subtree_com is from the forward pass before the last step's integration."""
    m = mujoco.MjModel.from_xml_string(floating_mjcf(robot))
    d = mujoco.MjData(m)
    d.qpos[2] += 2.0  # well above the ground
    mujoco.mj_forward(m, d)
    com0 = d.subtree_com[0].copy()
    n, dt = 200, m.opt.timestep
    for _ in range(n):
        mujoco.mj_step(m, d)
    assert np.allclose(d.subtree_com[0], com0 + [0, 0, -robot.gravity * dt ** 2 * (n - 1) * n / 2], atol=1e-9)
