"""The gait NLP as named terms (gaits.terms): one object per cost and constraint, with its name
and scale; the values follow their settings."""

import dataclasses

import numpy as np
import pytest

from driftless.gaits import load_library
from driftless.gaits.optimize import GaitOptConfig, GaitProblem, initial_guess
from driftless.gaits.terms import CONSTRAINTS, COSTS, LIBRARY_CONSTRAINTS, constraint_names, evaluate_terms


def test_every_term_has_one_unique_name():
    names = [t.name for t in COSTS] + [t.name for t in CONSTRAINTS] + [t.name for t in LIBRARY_CONSTRAINTS]
    assert len(names) == len(set(names)) and all(names)
    scales = {t.scale for t in COSTS + CONSTRAINTS + LIBRARY_CONSTRAINTS if t.scale}
    assert scales <= {f.name for f in dataclasses.fields(GaitOptConfig)}  # every scale is a [gaits] setting


@pytest.fixture(scope="module")
def problem(model):
    lib = load_library()
    cfg = GaitOptConfig().for_robot(model.params)
    tpl, z0, _ = initial_guess()
    prob = GaitProblem(model, lib.base, cfg, lib.fixed_points[0], cfg.domain_margin[0])
    n = 7 * prob.M
    v = np.concatenate([lib.base.alpha[:, 1:].ravel(), [abs(b) for b in lib.betas if b > 0][:1],
                        [lib.base.hs_aux]])[:n + len(prob.beta_index) + 1]
    return prob, v, cfg


def test_the_shipped_optimum_meets_every_named_constraint(problem):
    """At the shipped library's decision vector every constraint holds, and each value has its name."""
    prob, v, _ = problem
    ev = prob.evaluate_from(v, [np.array(z) for z in load_library().fixed_points])
    assert ev.ok and len(ev.cons) == len(prob.cons_names) == len(constraint_names(prob.cfg.names))
    worst = prob.cons_names[int(np.argmin(ev.cons))]
    assert ev.cons.min() >= 0, worst


def test_a_terms_scale_is_its_setting(problem):
    """Doubling a scale setting doubles its constraint (clearance) and quarters its cost term."""
    prob, v, cfg = problem
    starts = [np.array(z) for z in load_library().fixed_points]
    base = prob.evaluate_from(v, starts)
    for field, name in (("clearance_scale", "R1:clearance"), ("spread_scale", "fixed_point_spread")):
        other = GaitProblem(prob.model, prob.template, dataclasses.replace(cfg, **{field: 2 * getattr(cfg, field)}),
                            prob.z0, prob.margin).evaluate_from(v, starts)
        i = prob.cons_names.index(name)
        assert other.cons[i] == pytest.approx(2 * base.cons[i], rel=1e-12)
    heavy = GaitProblem(prob.model, prob.template, dataclasses.replace(cfg, torque_scale_nm=1e9, cop_scale_m=1e9,
                                                                       turn_scale_deg=1e9), prob.z0, prob.margin)
    assert heavy.evaluate_from(v, starts).cost < 1e-9 < base.cost  # the cost is its three scaled terms


def test_the_torque_constraint_is_the_share_of_the_motors_left(problem):
    """The shipped optimum's peak torque (22-30 N m) leaves most of the 150 N m motors: each
    primitive's torque constraint is 1 - peak / 150, and with the limit set below the peak the
    constraint is violated (negative), so an optimum cannot need more than the motors give."""
    from driftless.model.mjcf import TORQUE_LIMIT_NM
    prob, v, cfg = problem
    starts = [np.array(z) for z in load_library().fixed_points]
    ev = prob.evaluate_from(v, starts)
    peaks = [max(r.peak_torque_nm) for r in load_library().reports]
    assert cfg.max_torque_nm == TORQUE_LIMIT_NM == 150.0
    for name, peak in zip(cfg.names, peaks):
        assert ev.cons[prob.cons_names.index(f"{name}:torque")] == pytest.approx(1 - peak / 150.0, abs=1e-6)
        assert 10.0 < peak < 40.0
    weak = GaitProblem(prob.model, prob.template, dataclasses.replace(cfg, max_torque_nm=0.5 * min(peaks)), prob.z0,
                       prob.margin).evaluate_from(v, starts)
    assert all(weak.cons[prob.cons_names.index(f"{n}:torque")] < -0.5 for n in cfg.names)


def test_evaluate_terms_averages_the_costs_over_the_primitives(problem):
    from driftless.gaits.terms import Orbit
    prob, _, cfg = problem
    m = {k: 1.0 for k in ("min_normal_force", "max_friction_ratio", "impact_friction_ratio", "min_clearance",
                          "min_stance_knee", "max_swing_knee", "min_toe_distance", "liftoff_velocity",
                          "min_thetadot", "max_cop_offset", "finite")} | {f"u{i}": 20.0 for i in range(3, 10)}
    o = Orbit(m, m, 0.1, 0.0, 0.0, 1.0, [{"left": m}], 0.17, np.zeros(2))
    one, _ = evaluate_terms([o], cfg)
    two, cons = evaluate_terms([o, o], cfg)
    assert one == pytest.approx(two) and one == pytest.approx(1.0 + cfg.cop_weight * (1.0 / cfg.cop_scale_m) ** 2)
    assert len(cons) == 2 * len(CONSTRAINTS) + len(LIBRARY_CONSTRAINTS)
