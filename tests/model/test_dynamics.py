"""Swing-phase dynamics (1): structure, energy, mirror symmetry, URDF vs programmatic build."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from driftless.model.params import RobotParams
from driftless.model.chain import MIRROR_SIGNS, build_chain
from driftless.model.mirror import S_MIRROR
from driftless.model.robot import BipedModel, build_pinocchio


def random_states(rng, n=5):
    return [(rng.uniform(-0.6, 0.6, 9), rng.normal(0, 1.0, 9)) for _ in range(n)]


def test_mass_matrix_spd(model, rng):
    for q, _ in random_states(rng, 20):
        M = model.mass_matrix(q)
        assert np.allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 1e-6


def test_standing_com_and_mass(model):
    q = np.zeros(9)
    p = model.params
    expected_z = (2 * p.tibia_mass * 0.2 + 2 * p.femur_mass * 0.6 + p.torso_mass * (0.8 + 0.24)) / 32.0
    assert model.com(q) == pytest.approx([0.0, -0.1, expected_z], abs=1e-12)
    assert model.total_mass == pytest.approx(32.0)
    assert model.swing_toe(q) == pytest.approx([0.0, -0.2, 0.0], abs=1e-12)


def test_energy_conserved_without_input(model, rng):
    q0, qd0 = rng.uniform(-0.3, 0.3, 9), rng.normal(0, 0.5, 9)

    def f(t, x):
        return np.concatenate([x[9:], model.forward_dynamics(x[:9], x[9:], np.zeros(7))])

    sol = solve_ivp(f, (0, 1.0), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-12, atol=1e-12)
    E0 = model.energy(q0, qd0)
    E1 = model.energy(sol.y[:9, -1], sol.y[9:, -1])
    assert abs(E1 - E0) / abs(E0) < 1e-8


def test_yaw_invariance_of_dynamics(model, rng):
    for q, qd in random_states(rng, 3):
        q2 = q.copy()
        q2[0] += 0.7
        assert np.allclose(model.mass_matrix(q), model.mass_matrix(q2), atol=1e-12)
        assert np.allclose(model.nonlinear_effects(q, qd), model.nonlinear_effects(q2, qd), atol=1e-11)


def test_right_stance_is_mirrored_left(model, rng):
    right = BipedModel(model.params, side=-1)
    F = np.diag(MIRROR_SIGNS)
    for q, qd in random_states(rng, 5):
        qm, qdm = F @ q, F @ qd
        assert np.allclose(right.mass_matrix(q), F @ model.mass_matrix(qm) @ F, atol=1e-11)
        assert np.allclose(right.nonlinear_effects(q, qd), F @ model.nonlinear_effects(qm, qdm), atol=1e-10)
        assert np.allclose(right.com(q), S_MIRROR @ model.com(qm), atol=1e-12)
        assert np.allclose(right.swing_toe(q), S_MIRROR @ model.swing_toe(qm), atol=1e-12)


def _programmatic(params):
    """Build the same chain with Pinocchio's API directly (no URDF)."""
    ch = build_chain(params)
    m = pin.Model()
    parent = m.addJoint(0, pin.JointModelTranslation(), pin.SE3.Identity(), "root")
    for j in ch.joints:
        axis = np.array(j.axis)
        jm = pin.JointModelRevoluteUnaligned(axis)
        parent = m.addJoint(parent, jm, pin.SE3(np.eye(3), np.array(j.origin)), j.name)
        if j.body is not None:
            b = j.body
            m.appendBodyToJoint(parent, pin.Inertia(b.mass, np.array(b.com), np.diag(b.inertia)),
                                pin.SE3.Identity())
    m.gravity = pin.Motion(np.array([0, 0, -params.gravity, 0, 0, 0]))
    return m


def test_urdf_matches_programmatic_build(rng):
    params = RobotParams(hip_width=0.23, torso_com_height=0.3)
    a = build_pinocchio(params)
    b = _programmatic(params)
    da, db = a.createData(), b.createData()
    for q, qd in random_states(rng, 5):
        qe, ve = np.concatenate([np.zeros(3), q]), np.concatenate([np.zeros(3), qd])
        Ma, Mb = pin.crba(a, da, qe), pin.crba(b, db, qe)
        assert np.allclose(np.triu(Ma), np.triu(Mb), atol=1e-9)
        assert np.allclose(pin.nonLinearEffects(a, da, qe, ve), pin.nonLinearEffects(b, db, qe, ve), atol=1e-9)


def test_urdf_file_is_standard(tmp_path):
    import xml.etree.ElementTree as ET
    from driftless.model.urdf import urdf_string
    text = urdf_string(RobotParams())
    root = ET.fromstring(text)
    joints = [j for j in root.iter("joint") if j.get("type") == "revolute"]
    assert len(joints) == 9
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    m = pin.buildModelFromUrdf(str(path))
    assert m.nq == 9 and m.nv == 9
    assert sum(m.inertias[i].mass for i in range(m.njoints)) == pytest.approx(32.0)


def test_symbolic_rnea_equals_pinocchio(model, rng):
    import casadi as ca
    from driftless.control.symbolic import rnea
    q, qd, qdd = ca.SX.sym("q", 9), ca.SX.sym("qd", 9), ca.SX.sym("qdd", 9)
    f = ca.Function("f", [q, qd, qdd], list(rnea(model.chain, q, qd, qdd)))
    for Q, V in random_states(rng, 5):
        A = rng.normal(size=9)
        tau, F, toe = (np.array(x).ravel() for x in f(Q, V, A))
        ref = pin.rnea(model.model, model.data, model.ext(Q), model.ext(V), model.ext(A))
        assert np.allclose(tau, ref[3:], atol=1e-10)
        assert np.allclose(F, ref[:3], atol=1e-10)
        assert np.allclose(toe, model.swing_toe(Q), atol=1e-12)
