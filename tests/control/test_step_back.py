"""The step back's plan (R1 pushed backward by 3 N s at its step's start, above the bound): its
dynamics are Pinocchio's, it keeps every limit of the robot at its nodes (the knees bending the
way knees bend), the catch lands at rest on the ground behind the stance toe, and the re-step
runs on its own virtual constraints from double support's end onto the unpushed step's
pre-impact state."""

import dataclasses

import numpy as np
import pytest

from driftless.control.bezier import bezier_np
from driftless.control.contact_qp import ContactTerms
from driftless.control.step_back import StepBackConfig
from driftless.model.chain import THETA_GRAD
from driftless.model.robot import B_MATRIX
from driftless.walk import model_walker
from driftless.walk.step_back import restep_law, restep_stands
from tests.step_backs import plan, pushed_back

CFG = StepBackConfig()


@pytest.fixture(scope="module")
def planned():
    return plan(3.0), pushed_back(3.0)


def test_it_starts_at_the_pushed_state_and_each_phase_lasts_within_its_bounds(planned):
    p, (w, g, step, imp, qd0, _) = planned
    _, q, qd, *_ = p.reference(0.0)
    assert np.allclose(q, imp.q, atol=1e-9) and np.allclose(qd, qd0, atol=1e-9)
    for T, (lo, hi) in zip(p.durations, CFG.durations):
        assert lo - 1e-9 <= T <= hi + 1e-9


def test_the_plan_obeys_pinocchios_dynamics_and_the_robots_limits_at_every_node(planned):
    p, (w, *_) = planned
    m = w.plant
    for i, P in enumerate(p.nodes):
        for k in range(P["q"].shape[1]):
            q, qd, qdd, u, lam = (P[key][:, k] for key in ("q", "qd", "qdd", "u", "lam"))
            T = ContactTerms.at(m, q, qd)
            residual = T.M @ qdd + T.h - B_MATRIX @ u - T.J.T @ lam
            assert np.max(np.abs(residual)) < 1e-6, (i, k)
            F = T.stance_force(qdd, lam)
            assert F[2] >= CFG.min_force_n - 1e-6 and np.hypot(*F[:2]) <= CFG.mu * F[2] + 1e-6
            assert abs(u[0]) <= CFG.cop_fraction * 0.06 * F[2] + 1e-6 and np.max(np.abs(u)) <= 150.0 + 1e-6
            assert q[3] >= CFG.knee_margin_rad - 1e-6 and q[8] <= -CFG.knee_margin_rad + 1e-6  # knees bend one way
            if i == 1:  # double support: the rear toe pressed on the ground at the catch point
                assert lam[2] >= CFG.min_force_n - 1e-6 and np.hypot(*lam[:2]) <= CFG.mu * lam[2] + 1e-6
                assert np.allclose(T.p, p.catch_point, atol=1e-6)
            else:
                assert T.p[2] >= -1e-6 and not lam.any()


def test_the_catch_lands_at_rest_on_the_ground_behind_the_stance_toe(planned):
    p, (w, *_) = planned
    _, q, qd, *_ = p.reference(p.durations[0])
    T = ContactTerms.at(w.plant, q, qd)
    assert abs(p.catch_point[2]) < 1e-9 and p.catch_point[0] < -0.1  # on the ground, behind
    assert np.allclose(T.p, p.catch_point, atol=1e-6) and np.max(np.abs(T.v)) < 1e-6


def test_the_re_step_runs_on_its_own_path_from_double_supports_end_onto_the_target(planned):
    p, (*_, unpushed) = planned
    _, q, qd, *_ = p.reference(p.release_s)
    assert p.theta_start == pytest.approx(float(THETA_GRAD @ q), abs=1e-9)
    assert np.allclose(bezier_np(p.alpha, 0.0), q[2:], atol=1e-8)  # the path starts where double support ends
    assert p.theta_end == pytest.approx(float(THETA_GRAD @ unpushed.q), abs=1e-12)
    assert np.allclose(bezier_np(p.alpha, 1.0), unpushed.q[2:], atol=1e-8)  # and ends on the target
    slope = bezier_np(p.alpha, 1.0, 1) / (p.theta_end - p.theta_start)
    assert np.allclose(slope * float(THETA_GRAD @ unpushed.qd), unpushed.qd[2:], atol=1e-6)


def test_the_re_steps_knees_never_bend_backwards(planned):
    p, _ = planned
    path = np.array([bezier_np(p.alpha, s) for s in np.linspace(0.0, 1.0, 201)])
    assert np.all(path[:, 1] > 0) and np.all(path[:, 6] < 0)  # q4 (stance knee) > 0, q9 (swing knee) < 0


def test_the_plans_re_step_stands_as_an_hzd_step_and_one_off_its_path_does_not(planned):
    """``walk.step_back.restep_stands``: the plan's re-step, run as the walker runs it (the HZD
    law on its Bezier outputs, h_c matched) from the plan's own release state, reaches its
    touchdown on the controller's model; with its first output's path moved 0.3 rad after the
    release it falls."""
    p, (w, g, step, imp, qd0, _) = planned
    start = (step, imp.q, imp.qd)
    assert restep_stands(w.law, w.predict, start, p, CFG)
    for shift in (-0.3, 0.3):
        alpha = p.alpha.copy()
        alpha[0, 1:] += shift
        assert not restep_stands(w.law, w.predict, start, dataclasses.replace(p, alpha=alpha), CFG)


def test_a_built_problem_keeps_no_state_between_plans_and_its_floor_is_a_parameter(planned, monkeypatch):
    """The problem is built once per robot and settings (``control.step_back._problem``), the
    pushed and target states and the re-step's least theta' its parameters: a plan with the floor
    at 0.3 rad/s keeps it on the HZD re-step (0.2's keeps only 0.2), and the same push planned
    after it again gives the first plan, bit for bit."""
    p, (w, g, step, imp, qd0, _) = planned
    start = (step, imp.q, imp.qd)
    higher = dataclasses.replace(CFG, min_thetadot=0.3)
    monkeypatch.setattr(model_walker, "restep_floors", lambda config, recovery, near_stall: (higher,))
    p3 = w.step_back_plan(start, imp.q, qd0)
    monkeypatch.undo()
    again = w.step_back_plan(start, imp.q, qd0)
    assert again.durations == p.durations and np.array_equal(again.alpha, p.alpha)
    for a, b in zip(again.nodes, p.nodes):
        assert all(np.array_equal(a[k], b[k]) for k in a)
    for each, floor in ((p, 0.2), (p3, 0.3)):
        q, qd = each.nodes[1]["q"][:, -1], each.nodes[1]["qd"][:, -1]
        law = restep_law(w.law, step.surface, step.gait, each, q, qd, step.outputs.sign, CFG)
        assert floor - 0.005 <= w.predict(law, q, qd).least_thetadot < floor + 0.05
