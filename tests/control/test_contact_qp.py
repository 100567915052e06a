"""The contact QP and its dynamics: single support is the pinned model's, double support holds
the rear toe with a force that balances Newton's law, and the QP gives back the torques of
accelerations it can reach, within the robot's limits, or nothing."""

import numpy as np
import pinocchio as pin
import pytest

from driftless.control.contact_qp import ContactTerms, contact_torques
from driftless.gaits import load_library
from driftless.walk import ExecConfig, WalkerSpec

LIB = load_library()


@pytest.fixture(scope="module")
def sampled():
    """The model and a sample of R1's orbit early in a step (q, qd, the u applied there)."""
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=8).build()
    out = w.stride_from(LIB.gaits[0], w.reset(LIB.gaits[0], LIB.fixed_points[0]))
    rec = out.records[0][1]
    return w.plant, rec.q[1], rec.qd[1], rec.u[1]


@pytest.fixture(scope="module")
def standing(sampled):
    """Both toes on the ground at rest: the orbit's post-impact posture, velocity zero."""
    from driftless.model.impact import impact
    m = sampled[0]
    w = WalkerSpec(LIB.robot, ExecConfig(), samples=0).build()
    st = w.reset(LIB.gaits[0], LIB.fixed_points[0])
    return m, impact(m, st.q, st.qd).q


def test_single_support_is_the_pinned_dynamics_and_its_pin_force(sampled):
    m, q, qd, u = sampled
    T = ContactTerms.at(m, q, qd)
    qdd, lam = T.accelerations(u, None)
    assert np.allclose(qdd, m.forward_dynamics(q, qd, u), atol=1e-9) and not lam.any()
    assert np.allclose(T.stance_force(qdd, lam), m.ground_reaction(q, qd, qdd), atol=1e-7)
    assert np.allclose(T.p, m.swing_toe(q), atol=1e-12) and np.allclose(T.v, m.swing_toe_velocity(q, qd), atol=1e-12)


def test_double_support_holds_the_rear_toe_and_the_two_forces_obey_newton(standing):
    m, q = standing
    T = ContactTerms.at(m, q, np.zeros(9))
    assert abs(T.p[2]) < 1e-9  # the rear toe is on the ground
    u = np.array([2.0, -5.0, 8.0, 3.0, -4.0, 6.0, 1.0])
    qdd, lam = T.accelerations(u, T.p, (200.0, 20.0))
    assert np.max(np.abs(T.J @ qdd + T.Jdqd)) < 1e-8  # at rest on its point: it does not accelerate
    qe, ae = m.ext(q), m.ext(qdd)
    pin.centerOfMass(m.model, m.data, qe, np.zeros(12), ae)
    gravity = np.array([0.0, 0.0, -LIB.robot.gravity])
    newton = m.total_mass * (m.data.acom[0] - gravity)
    assert np.allclose(T.stance_force(qdd, lam) + lam, newton, atol=1e-6)


def test_the_qp_gives_back_the_torques_of_accelerations_it_can_reach(sampled):
    m, q, qd, u = sampled
    T = ContactTerms.at(m, q, qd)
    want = m.forward_dynamics(q, qd, u)
    out = contact_torques(T, [(np.eye(9), want, 1.0)], None, 0.7, 0.06, 150.0, torque_weight=1e-9)
    assert out is not None
    got, lam, F = out
    assert np.max(np.abs(got - u)) < 1e-3 and np.max(np.abs(lam)) < 1e-9
    assert np.allclose(F, m.ground_reaction(q, qd, want), atol=1e-2)


def test_in_double_support_the_qp_stays_within_the_friction_pyramids_the_plate_and_the_motors(standing):
    m, q = standing
    T = ContactTerms.at(m, q, np.zeros(9))
    mu, cop, umax, fmin = 0.6, 0.05, 150.0, 5.0
    out = contact_torques(T, [(np.eye(9), np.zeros(9), 1.0)], T.p, mu, cop, umax, min_force=fmin, torque_weight=1e-9)
    assert out is not None
    u, lam, F = out
    qdd, lam_plant = T.accelerations(u, T.p, (200.0, 20.0))
    assert np.max(np.abs(qdd)) < 1e-2 and np.allclose(lam_plant, lam, atol=0.1)  # it stands
    k = mu / np.sqrt(2.0) + 1e-6
    for f in (F, lam):
        assert f[2] >= fmin - 1e-6 and abs(f[0]) <= k * f[2] and abs(f[1]) <= k * f[2]
    assert abs(u[0]) <= cop * F[2] + 1e-6 and np.max(np.abs(u)) <= umax + 1e-6
    assert lam[2] > 0.1 * m.total_mass * LIB.robot.gravity  # the rear toe carries weight


def test_no_torques_within_motors_too_weak_to_hold_the_robot(standing):
    m, q = standing
    T = ContactTerms.at(m, q, np.zeros(9))
    weight = LIB.robot.gravity * m.total_mass  # each toe asked for the whole weight, on motors of 1 N m
    assert contact_torques(T, [(np.eye(9), np.zeros(9), 1.0)], T.p, 0.6, 0.05, 1.0, min_force=weight) is None
