"""Pushes on the full-order model and the push test (push-recovery issue, part)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from driftless.errors import ConfigError
from driftless.experiments.push import PushConfig, SurvivableConfig, push_study, pushed_trial, survivable_push
from driftless.gaits import load_library
from driftless.walk import ExecConfig, Frame, Push, WalkerSpec
from driftless.walk.model_walker import pelvis_velocity_jump
from tests.walkers import model_walker


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def fo(model):
    return model_walker(model)


@pytest.fixture(scope="module")
def spec(model):
    return WalkerSpec(model.params, ExecConfig(), samples=0)


def _walk(fo, lib, push, p=0):
    g = lib.gaits[p]
    return fo.stride_from(g, fo.reset(g, np.array(lib.reports[p].z_star)), push)


def test_a_zero_push_changes_nothing(fo, lib):
    """Splitting a phase at the push point and adding nothing leaves the stride as it was (to the
    integrator's tolerance)."""
    a, b = _walk(fo, lib, None), _walk(fo, lib, Push(0, 0.3, (0.0, 0.0)))
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-8 and np.max(np.abs(a.com_end - b.com_end)) < 1e-8


def test_the_jump_is_the_impulse_through_the_mass_matrix(model, fo, lib):
    """M(q) dqd = J_pelvis^T P, and the pelvis's velocity changes along P (positive work)."""
    g = lib.gaits[0]
    st = fo.reset(g, np.array(lib.reports[0].z_star))
    P = Push(0, 0.5, (2.0, -1.0))
    J = model.frame_jacobian(st.q, "pelvis")[:3, 3:]
    for frame, p_model in ((st.frame, [2.0, 1.0, 0.0]), (Frame(st.frame.p, False), [2.0, -1.0, 0.0])):
        assert frame.mirrored == (p_model[1] > 0)  # mirrored: world y is model -y
        dqd = pelvis_velocity_jump(model, st.q, P.vector, frame)
        assert np.allclose(model.mass_matrix(st.q) @ dqd, J.T @ np.array(p_model), atol=1e-12)
        assert float((J @ dqd) @ np.array(p_model)) > 0


@pytest.mark.parametrize("step", [0, 1])
def test_a_forward_push_speeds_the_stride_up_in_both_stances(fo, lib, step):
    """Mid-step, whichever stance (mirrored or not) it lands in, a forward push (along the
    heading) ends the stride with a larger theta' than no push, and a backward one with less."""
    base = _walk(fo, lib, None)
    fwd, back = _walk(fo, lib, Push(step, 0.5, (1.0, 0.0))), _walk(fo, lib, Push(step, 0.5, (-1.0, 0.0)))
    assert fwd.z_next[1] > base.z_next[1] + 5e-4 and back.z_next[1] < base.z_next[1] - 5e-4


def test_push_study_counts_and_recovers(spec, lib):
    """A small push: no fall, and the walk returns to z* (the gait is stable)."""
    res = push_study(spec, lib.gaits[0], lib.reports[0].z_star, PushConfig("R1", 0.5, 2, 2, 6), progress=False)
    s = res.summary()
    assert s["trials"] == 4 and s["falls"] == 0 and 0 < s["worst_dz"] < 0.05
    assert s["not_recovered"] == 0 and 1 <= s["recovered_strides"] <= 6
    bigger = push_study(spec, lib.gaits[0], lib.reports[0].z_star, PushConfig("R1", 1.0, 2, 2, 6),
                        progress=False).summary()
    assert bigger["worst_dz"] > s["worst_dz"]


@pytest.mark.parametrize("kw", [dict(phases=0), dict(directions=-1), dict(strides=True), dict(impulse_ns=-1.0),
                                dict(impulse_ns=float("nan")), dict(recovered_tol=0.0)])
def test_bad_push_settings_are_config_errors(spec, lib, kw):
    with pytest.raises(ConfigError):
        push_study(spec, lib.gaits[0], lib.reports[0].z_star, PushConfig(**(dict(impulse_ns=1.0, phases=2,
                                                                                   directions=2, strides=2) | kw)),
                   progress=False)


def test_cli_push_json_keys():
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "push", "--primitive", "R2", "--impulse-ns", "0.5",
                        "--phases", "1", "--directions", "2", "--strides", "3", "--json", "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"trials", "falls", "worst_dz", "recovered_strides"} <= set(d) and d["trials"] == 2


@pytest.mark.parametrize("argv", [["--primitive", "R9", "--impulse-ns", "1"], ["--primitive", "R1", "--impulse-ns", "-2"],
                                  ["--primitive", "R1", "--impulse-ns", "1", "--phases", "0"]])
def test_cli_push_bad_input_exits_2(argv):
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "push", "--quiet", *argv], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


DOWN = Push(0, 0.8, (0.0, 0.0, -10.0))  # pressed down late in the step: the swing toe lands early


def test_an_early_touchdown_is_an_impact_and_the_robot_walks_on(model, lib):
    """Pressed down late in the step, the swing toe lands before theta- (past the least progress,
    moving down, inside the friction cone): that is an impact, the next step starts from it with
    h_c matched, and the walk returns to z*."""
    from driftless.control.hzd import theta_of
    fo = model_walker(model)
    g, z = lib.gaits[0], lib.fixed_points[0]
    fo.reset(g, z)
    o = fo.stride(g, DOWN)
    touch = [theta_of(r.q_end) for _, r in o.records if r.touchdown]
    th_minus = fo.law.surface(g).theta_minus
    assert len(touch) == 2 and touch[0] < th_minus - 1e-3 and touch[1] == pytest.approx(th_minus, abs=5e-4)
    for _ in range(4):
        fo.stride(g)
    assert np.linalg.norm(fo.state.z - z) < 1e-3


def test_touchdowns_without_the_impact_conditions_are_falls(model, lib, monkeypatch):
    """The same early touchdown before the least progress is a fall ("clearance"), and a toe that
    reaches the ground without moving down is a scuff."""
    from driftless.errors import GaitFailure
    g, z = lib.gaits[0], lib.fixed_points[0]
    strict = model_walker(model, min_touchdown_progress=0.999)
    with pytest.raises(GaitFailure, match="early") as e:
        strict.stride_from(g, strict.reset(g, z), DOWN)
    assert e.value.kind == "clearance"
    fo = model_walker(model)
    monkeypatch.setattr(type(model), "swing_toe_velocity", lambda self, q, qd: np.zeros(3))
    with pytest.raises(GaitFailure, match="grazed") as e:
        fo.stride_from(g, fo.reset(g, z))
    assert e.value.kind == "scuff"


def test_the_survivable_push_is_survived_and_a_little_more_is_not(spec, lib):
    """The bisection's answer, in each direction: the walks at that impulse all stand, and one
    resolution step more makes one fall (or the answer is the search's top)."""
    g, z = lib.gaits[0], lib.reports[0].z_star
    res = survivable_push(spec, g, z, "R1", SurvivableConfig(directions=2, phases=1, strides=1, max_ns=8.0, tol=1.0),
                          progress=False)
    assert res.directions_deg == (0.0, 180.0) and len(res.survivable_ns) == 2
    for d, s in zip(res.directions_deg, res.survivable_ns):
        assert not pushed_trial(spec, g, z, d, 0.0, s, 1, 1e-3).fell
        if s < res.max_ns:
            assert pushed_trial(spec, g, z, d, 0.0, min(s + res.tol, res.max_ns), 1, 1e-3).fell
    assert res.survivable_ns[1] < res.max_ns  # a backward push at the step's start topples R1 within 8 N s


def test_the_scanned_envelope_is_survived_at_each_phase_and_one_step_more_is_not(spec, lib):
    """The scan's answer per direction and phase: every push of the grid up to it stands, the next
    one falls (or it is the top); per direction it is the least over the phases, and the bound per
    phase is the push study's."""
    g, z = lib.gaits[0], lib.reports[0].z_star
    c = SurvivableConfig(directions=2, phases=2, strides=1, max_ns=3.0, tol=1.0, search="scan")
    res = survivable_push(spec, g, z, "R1", c, progress=False)
    assert res.search == "scan" and np.shape(res.by_phase) == np.shape(res.bound_by_phase) == (2, 2)
    for d, row in zip(res.directions_deg, res.by_phase):
        for k, s in enumerate(row):
            for j in np.arange(c.tol, s + 1e-9, c.tol):
                assert not pushed_trial(spec, g, z, d, k / c.phases, float(j), 1, 1e-3).fell
            if s < c.max_ns:
                assert pushed_trial(spec, g, z, d, k / c.phases, s + c.tol, 1, 1e-3).fell
    assert res.survivable_ns == tuple(min(r) for r in res.by_phase)
    assert res.by_phase[1][0] < c.max_ns  # backward at the step's start falls within 3 N s
    assert math.isinf(res.bound_by_phase[0][0]) and math.isfinite(res.bound_by_phase[1][0])
    assert res.bound_ns == tuple(min(r) for r in res.bound_by_phase)


@pytest.mark.parametrize("kw", [dict(directions=0), dict(phases=0), dict(max_ns=float("nan")), dict(tol=0.0),
                                dict(max_ns=-1.0), dict(strides=1.5), dict(search="golden")])
def test_bad_survivable_push_settings_are_config_errors(spec, lib, kw):
    with pytest.raises(ConfigError):
        survivable_push(spec, lib.gaits[0], lib.reports[0].z_star, "R1", SurvivableConfig(**kw), progress=False)


def test_the_event_feedback_brings_a_pushed_walk_back_sooner(model, lib):
    """With the LQR stride law on, the same pushes leave a smaller deviation two strides later
    and return to |z - z*| < 1e-3 no later than open loop."""
    from driftless.control.event_feedback import design_event_feedback
    law = design_event_feedback(model, lib.gaits[:1], lib.fixed_points[:1], r_weight=0.1)
    z, cfg = lib.reports[0].z_star, PushConfig("R1", 1.0, 2, 2, 6)
    off = push_study(WalkerSpec(model.params, samples=0), lib.gaits[0], z, cfg, progress=False)
    on = push_study(WalkerSpec(model.params, samples=0, feedback=law), lib.gaits[0], z, cfg, progress=False)
    a, b = off.summary(), on.summary()
    assert a["falls"] == b["falls"] == 0 and b["recovered_strides"] < a["recovered_strides"]
    for t_off, t_on in zip(off.trials, on.trials):
        assert t_on.recovered <= t_off.recovered


def test_cli_push_with_event_feedback(tmp_path):
    cfg = tmp_path / "fb.toml"
    cfg.write_text("[feedback]\nevent_feedback = true\nfeedback_r = 0.1\n")
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "push", "--primitive", "R1", "--impulse-ns", "1",
                        "--phases", "1", "--directions", "1", "--strides", "4", "--json", "--quiet", "--config",
                        str(cfg)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["falls"] == 0


def test_a_push_changes_the_com_velocity_by_the_impulse_over_the_mass(model, fo, lib):
    """Linear momentum. With the toe free (extended coordinates), an impulse P on the pelvis
    changes the CoM velocity by exactly P / m_total. Pinned (how pushes are applied), the toe's
    reaction impulse L adds to it: m_total dv_com = P + L, where L is what the pin needs
    (M_e [0; dqd] = J^T P + [L; 0])."""
    import pinocchio as pin
    g = lib.gaits[0]
    st = fo.reset(g, np.array(lib.reports[0].z_star))
    q, m = st.q, model.total_mass
    Me, _ = model.extended_terms(q, np.zeros(9))
    J = model.frame_jacobian(q, "pelvis")[:3]
    P = np.array([2.0, -1.0, 0.0])

    def dv_com(dve):
        pin.centerOfMass(model.model, model.data, model.ext(q), dve)
        return model.data.vcom[0].copy()
    free = np.linalg.solve(Me, J.T @ P)
    assert np.allclose(dv_com(free), P / m, atol=1e-12)
    frame = Frame(st.frame.p, False)  # unmirrored: the world impulse is the model's
    dqd = pelvis_velocity_jump(model, q, Push(0, 0.5, (2.0, -1.0)).vector, frame)
    pinned = np.concatenate([np.zeros(3), dqd])
    residual = Me @ pinned - J.T @ P
    assert np.allclose(residual[3:], 0.0, atol=1e-10)  # only the toe's rows carry a reaction
    assert np.allclose(m * dv_com(pinned), P + residual[:3], atol=1e-10)
