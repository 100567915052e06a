"""The impact map (2)-(3) and the relabeling between stances."""

import numpy as np
import pinocchio as pin
import pytest

from driftless.control.gait import configuration
from driftless.gaits import load_library
from driftless.model.impact import impact
from driftless.model.mirror import S_MIRROR, relabel
from driftless.model.robot import BipedModel


@pytest.fixture(scope="module")
def touchdown(model):
    """A nominal pre-impact state: the shipped R1 gait's posture and velocity at its fixed point."""
    lib = load_library()
    g = lib.gaits[0]
    q = configuration(g.theta_minus, g.alpha[:, -1])
    q[0] = 0.3
    from driftless.control.surface import build_surface
    s = build_surface(model, g)
    return q, s.A_minus @ np.array(lib.reports[0].z_star)


def angular_momentum_about(model, q_e, v_e, point):
    pin.computeCentroidalMomentum(model.model, model.data, q_e, v_e)
    h = model.data.hg
    c = model.data.com[0]
    return h.angular + np.cross(c - point, h.linear)


def test_toe_on_ground_and_descending(model, touchdown):
    q, qd = touchdown
    assert abs(model.swing_toe(q)[2]) < 1e-9
    assert model.swing_toe_velocity(q, qd)[2] < 0


def test_new_stance_toe_stops_and_old_lifts_off(model, touchdown):
    q, qd = touchdown
    r = impact(model, q, qd)
    J = model.frame_jacobian(q, "swing_toe")[:3]
    assert np.allclose(J @ r.qd_e_plus, 0.0, atol=1e-12)
    assert r.old_toe_velocity[2] >= 0.0


def test_angular_momentum_about_impact_point_is_conserved(model, touchdown):
    q, qd = touchdown
    r = impact(model, q, qd)
    qe = model.ext(q)
    p = model.swing_toe(q)
    before = angular_momentum_about(model, qe, model.ext(qd), p)
    after = angular_momentum_about(model, qe, r.qd_e_plus, p)
    assert np.allclose(before, after, atol=1e-10)


def test_impulse_pushes_up_inside_friction_cone(model, touchdown):
    q, qd = touchdown
    F = impact(model, q, qd).impulse
    assert F[2] > 0 and np.hypot(F[0], F[1]) <= 0.7 * F[2]


def test_relabeled_state_is_the_same_physical_motion(model, touchdown):
    """After relabel + mirror, every body is where it was and moves as it did: x_new = S (x_old - p2)."""
    q, qd = touchdown
    r = impact(model, q, qd)
    p2 = model.swing_toe(q)
    old, new = model.body_positions(q), model.body_positions(r.q)
    pairs = {"stance_knee": "swing_knee", "stance_hip": "swing_hip", "swing_hip": "stance_hip",
             "swing_knee": "stance_knee", "swing_toe": "stance_toe", "stance_toe": "swing_toe"}
    for a, b in pairs.items():
        assert np.allclose(new[a], S_MIRROR @ (old[b] - p2), atol=1e-12)
    v_old = model.com_velocity(q, r.qd_e_plus[3:]) + r.qd_e_plus[:3]
    assert np.allclose(model.com_velocity(r.q, r.qd), S_MIRROR @ v_old, atol=1e-10)


def test_relabel_twice_returns_the_configuration(model, rng):
    """Left -> right -> left: relabeling (with the mirror) is an involution on the configuration."""
    for _ in range(5):
        q, qd = rng.uniform(-0.4, 0.4, 9), rng.normal(size=9)
        R = model.body_rotation(q, "swing_tibia")
        w = model.frame_jacobian(q, "swing_tibia")[3:, 3:] @ qd
        q1, qd1 = relabel(q, qd, R, w)
        R1 = model.body_rotation(q1, "swing_tibia")
        w1 = model.frame_jacobian(q1, "swing_tibia")[3:, 3:] @ qd1
        q2, qd2 = relabel(q1, qd1, R1, w1)
        assert np.allclose(q2, q, atol=1e-10)
        assert np.allclose(qd2, qd, atol=1e-9)


def test_genuine_right_stance_model_agrees(model, touchdown):
    """The post-impact state in a genuine right-stance model (hip offset flipped, no mirroring)
    reproduces the same world positions and velocities as the mirrored left model."""
    from driftless.model.chain import MIRROR_SIGNS
    q, qd = touchdown
    r = impact(model, q, qd)
    right = BipedModel(model.params, side=-1)
    qR, qdR = MIRROR_SIGNS * r.q, MIRROR_SIGNS * r.qd  # right-stance coordinates, unmirrored
    p2 = model.swing_toe(q)
    assert np.allclose(right.com(qR) + p2, model.com(q), atol=1e-12)
    v_old = model.com_velocity(q, r.qd_e_plus[3:]) + r.qd_e_plus[:3]
    assert np.allclose(right.com_velocity(qR, qdR), v_old, atol=1e-10)
    assert np.allclose(right.swing_toe(qR) + p2, np.zeros(3), atol=1e-12)  # the old stance toe
