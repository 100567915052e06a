"""The shipped gait library (issue: gait primitives found by optimisation)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from driftless.gaits import GaitOptConfig, initial_guess, load_library
from driftless.gaits.optimize import optimize_parameters

SHOW_KEYS = {"name", "z_star", "eigenvalues", "dq1_deg", "l_m", "s_rad", "step_length_m", "speed_mps",
             "stride_time_s", "peak_torque_nm", "min_normal_force_n", "max_friction_ratio", "max_cop_offset_m"}


@pytest.fixture(scope="module")
def lib():
    return load_library()


@pytest.fixture(scope="module")
def maps(model, lib):
    return lib.stride_maps(model)


def test_fixed_point_residuals_and_stability(lib, maps):
    for r, sm in zip(lib.reports, maps):
        z = np.array(r.z_star)
        assert np.max(np.abs(sm.rho(z) - z)) <= 1e-10
        ev = np.linalg.eigvals(sm.jacobian(z))
        assert np.max(np.abs(ev)) < 0.8
        assert np.allclose(sorted(np.abs(ev)), sorted(np.hypot(*np.array(r.eigenvalues).T)), atol=1e-8)


def test_feasible_along_every_orbit(lib, maps):
    mg = 32.0 * 9.81
    for r, sm in zip(lib.reports, maps):
        res = sm(np.array(r.z_star))  # raises GaitFailure if any check fails
        for step in ("left", "right"):
            m = res.metrics[step]
            assert m["min_normal_force"] > 0.1 * mg
            assert m["max_friction_ratio"] <= 0.7 and m["impact_friction_ratio"] <= 0.7
            assert m["min_clearance"] > 0 and m["min_thetadot"] > 0
            assert m["min_stance_knee"] >= 0.02 - 1e-9 and m["max_swing_knee"] <= -0.02 + 1e-9


def test_shared_base_and_mirror(lib, maps):
    """R2 and R3 share the base and differ in the sign of beta: R3 = mirror(R2). Their strides are
    the same two mirrored steps in the other order, so dq1 flips sign, the eigenvalues agree and
    z*_3 is R2's state at its mid-stride impact."""
    assert lib.betas[0] == 0.0 and lib.betas[2] == -lib.betas[1] != 0.0
    r2, r3 = lib.reports[1], lib.reports[2]
    assert r3.dq1_deg == pytest.approx(-r2.dq1_deg, abs=1e-8)
    assert r2.dq1_deg > 0 > r3.dq1_deg
    _, meta, _ = maps[1]._raw(np.array(r2.z_star))
    assert np.allclose(meta[4:6], r3.z_star, atol=1e-9)
    assert r2.spectral_radius == pytest.approx(r3.spectral_radius, abs=1e-7)
    assert maps[0].surface.theta_plus == maps[1].surface.theta_plus == maps[2].surface.theta_plus


def test_targets(lib):
    r1, r2 = lib.reports[0], lib.reports[1]
    assert abs(r1.dq1_deg) < 1e-8
    cfg = GaitOptConfig()
    assert r1.step_length_m == pytest.approx(cfg.step_length_m, abs=cfg.step_length_tol_m + 1e-9)
    assert r2.dq1_deg > 40.0  # target 45 deg per stride
    assert all(r.max_cop_offset_m <= 0.15 for r in lib.reports)


def test_show_json_contract(tmp_path):
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "gaits", "show", "--json"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert [x["name"] for x in rows] == ["R1", "R2", "R3"]
    assert all(SHOW_KEYS <= set(x) for x in rows)


def test_short_optimisation_is_reproducible(model):
    """Two short runs from the same seed give bit-identical results."""
    template, z0, beta0 = initial_guess()
    cfg = GaitOptConfig(rounds=(1,), domain_margin=(0.03,), recentre_every=2, seed=3, init_jitter=1e-3)
    a = optimize_parameters(model, template, cfg, z0, beta0, progress=False, require_feasible=False)
    b = optimize_parameters(model, template, cfg, z0, beta0, progress=False, require_feasible=False)
    assert np.array_equal(a[0].alpha, b[0].alpha) and a[1] == b[1] and a[3] == b[3]
    assert not np.array_equal(a[0].alpha[:, 1:], template.alpha[:, 1:])  # it did move


def test_other_primitive_sets_from_config(model, tmp_path):
    """Five turning rates from a [gaits] table: one beta per |turn|, mirrored signs."""
    from driftless.gaits.optimize import GaitProblem
    from driftless.config import RunConfig
    cfg_file = tmp_path / "run.toml"
    cfg_file.write_text('[gaits]\nnames = ["S", "L20", "R20", "L45", "R45"]\nturn_deg = [0.0, 20.0, -20.0, 45.0, -45.0]\n')
    cfg = RunConfig.load(cfg_file).gaits
    template, z0, beta0 = initial_guess()
    prob = GaitProblem(model, template, cfg, z0, margin=0.0)
    assert len(prob.beta_index) == 2
    betas = np.array([0.05, 0.17])
    assert [prob.beta_of(p, betas) for p in range(5)] == [0.0, 0.05, -0.05, 0.17, -0.17]
    v = np.concatenate([template.alpha[:, 1:].ravel(), betas, [0.0]])  # hs_aux = 0
    ev = prob.evaluate(v)
    assert len(ev.cons) == len(prob.cons_names) == 15 * 5 + 3
    assert ev.turn_deg[1] == pytest.approx(-ev.turn_deg[2], abs=1e-8) and ev.turn_deg[3] > ev.turn_deg[1] > 0


def test_bad_gait_config_is_rejected(tmp_path):
    from driftless.errors import ConfigError
    from driftless.config import RunConfig
    f = tmp_path / "run.toml"
    f.write_text('[gaits]\nnames = ["A", "B"]\nturn_deg = [0.0]\n')
    with pytest.raises(ConfigError, match="turn_deg"):
        RunConfig.load(f)
    f.write_text('[gaits]\nrounds = [3, 4]\n')
    with pytest.raises(ConfigError, match="rounds"):
        RunConfig.load(f)


def test_gaits_refuses_a_library_for_which_theorem1_fails(tmp_path):
    """The previous optimum kept (no second turning coefficient, no spread bound) and kappa = 0.003:
    the sets M_p(kappa) grow past the certified domain, so `gaits` reports the
    certificate, writes nothing and exits 3 (and writes with --uncertified-ok)."""
    cfg = tmp_path / "run.toml"
    cfg.write_text("[gaits]\nrounds = [1]\nturn_aux = false\nmax_fixed_point_spread = 1.0\n[certificate]\nkappa = 0.003\n")
    out = tmp_path / "lib.json"
    args = [sys.executable, "-m", "driftless.cli", "gaits", "--out", str(out), "--config", str(cfg), "--quiet",
            "--cache", str(tmp_path / "cache")]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 3 and not out.exists() and "Traceback" not in r.stderr
    assert "Theorem 1 holds: False" in r.stdout and "M-bar is not inside" in r.stderr
    r = subprocess.run(args + ["--uncertified-ok"], capture_output=True, text=True)
    assert r.returncode == 0 and out.exists()


def test_turning_direction_has_two_coefficients(lib):
    """h_s acts on q7 with beta and on q5 with beta * hs_aux; hs_aux survives the JSON round trip and
    a bad one is refused."""
    from driftless.control.gait import GaitParams
    from driftless.errors import ConfigError
    g = lib.gait(1)
    v = g.hs_vector()
    assert v[g.hs_index] == g.beta and v[g.hs_aux_index] == pytest.approx(g.beta * g.hs_aux)
    assert np.count_nonzero(v) == 2 and lib.base.hs_aux != 0.0
    assert np.allclose(lib.gait(0).hs_vector(), 0.0)  # R1 walks straight
    back = GaitParams.from_dict(json.loads(json.dumps(g.to_dict())))
    assert back.hs_aux == g.hs_aux and np.array_equal(back.hs_vector(), v)
    with pytest.raises(ConfigError, match="hs_aux"):
        GaitParams(g.alpha, g.theta_minus, hs_aux=0.1, hs_aux_index=g.hs_index)


def test_targets_scale_with_the_robot_and_are_todays_for_todays_robot():
    from driftless.gaits import GaitOptConfig
    from driftless.model.params import RobotParams
    cfg = GaitOptConfig()
    same = cfg.for_robot(RobotParams())
    assert same.targets() == cfg.targets()  # the defaults give today's targets for today's robot
    tall = RobotParams(femur_length=0.44, tibia_length=0.44, hip_width=0.25)
    t = cfg.for_robot(tall).targets()
    assert t["step_length_m"] == pytest.approx(0.34 * 1.1)
    assert t["max_cop_m"] == 0.06  # the foot does not grow with the legs (issue 28)
    short = cfg.for_robot(RobotParams(femur_length=0.36, tibia_length=0.36)).targets()
    assert short["max_cop_m"] == pytest.approx(0.06 * 0.9)
    assert t["min_toe_distance_m"] == pytest.approx(0.08 * 1.25)
    assert t["min_thetadot"] == pytest.approx(0.3 / np.sqrt(1.1))  # Froude: rates scale as sqrt(g / l)
    assert t["domain_margin"] == pytest.approx([0.06 / np.sqrt(1.1)])
    assert GaitOptConfig(scale_to_robot=False).for_robot(tall).step_length_m == 0.34


def test_robot_continuation_stages_are_valid_robots():
    from driftless.gaits.optimize import interpolate_robot, robot_stages
    from driftless.model.params import RobotParams
    a, b = RobotParams(), RobotParams(femur_length=0.436, tibia_length=0.436, torso_mass=15.0)
    assert robot_stages(a, b, 0.05) == 5 and robot_stages(a, b, 0.25) == 1 and robot_stages(a, a, 0.05) == 1
    assert interpolate_robot(a, b, 0.0) == a and interpolate_robot(a, b, 1.0) == b
    mid = interpolate_robot(a, b, 0.5)
    assert mid.torso_mass == pytest.approx(13.5) and mid.femur_length == pytest.approx(0.418)


def test_a_failed_robot_stage_is_retried_at_half_the_step(monkeypatch):
    """Continuation to a robot 10 % larger in one stage: a stand-in optimiser that finds nothing
    when a stage changes the legs by more than 6 % fails the full step, succeeds at half of it and
    goes on at that step; with no halvings allowed, or a step that stays too long, it fails, naming
    the stage and the halvings."""
    import driftless.gaits.optimize as opt
    from driftless.errors import DriftlessError
    from driftless.model.params import RobotParams
    from driftless.model.robot import BipedModel
    lib = load_library()
    solved = [RobotParams().femur_length]

    def stand_in(model, template, cfg, z0, beta0, progress, label, engine):
        if model.params.femur_length / solved[-1] - 1 > 0.06:
            raise DriftlessError("gait optimisation: infeasible")
        solved.append(model.params.femur_length)
        return lib.base, lib.betas, lib.fixed_points, []
    monkeypatch.setattr(opt, "optimize_parameters", stand_in)
    monkeypatch.setattr(opt, "build_library", lambda model, base, names, betas, z, steps, prov: prov)
    big = BipedModel(RobotParams(femur_length=0.44))  # 0.4 m * 1.1
    prov = opt.optimize_library(big, GaitOptConfig(robot_step=0.1), progress=False)
    assert [s["fraction"] for s in prov["robot_stages"]] == pytest.approx([0.5, 1.0])
    assert solved == pytest.approx([0.40, 0.42, 0.44]) and prov["robot_stages"][-1]["robot"] == big.params.to_dict()
    solved[1:] = []
    with pytest.raises(DriftlessError, match=r"robot stage 1 \(100 % of the way to this robot\): gait optimisation"):
        opt.optimize_library(big, GaitOptConfig(robot_step=0.1, robot_step_halvings=0), progress=False)
    solved[1:] = []
    far = BipedModel(RobotParams(femur_length=0.6))  # 50 %: the halved step (25 %) still fails
    with pytest.raises(DriftlessError, match="after 1 halvings of robot_step"):
        opt.optimize_library(far, GaitOptConfig(robot_step=0.5, robot_step_halvings=1), progress=False)


def test_a_library_goes_with_its_robot(tmp_path):
    """Another robot without a stored library gets the one line of the issue; a library used with
    another robot is refused; --library alone takes the library's own robot."""
    robot = tmp_path / "big.toml"
    robot.write_text("torso_mass = 13.0\n")
    base = [sys.executable, "-m", "driftless.cli", "certify", "--quiet", "--cache", str(tmp_path / "c")]
    r = subprocess.run(base + ["--robot", str(robot)], capture_output=True, text=True)
    assert r.returncode == 2 and "no gait library for this robot: run driftless gaits --robot" in r.stderr
    from driftless.gaits import shipped_library_path
    r = subprocess.run(base + ["--robot", str(robot), "--library", str(shipped_library_path())],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "made for another robot" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "gaits", "show", "--json"], capture_output=True,
                       text=True)
    assert r.returncode == 0


def test_seeded_continuation_on_a_short_schedule_reproduces_itself():
    """Another robot: continuation from the shipped library (one stage, one round), twice, bit for bit."""
    from driftless.gaits import GaitOptConfig, optimize_library
    from driftless.model.params import RobotParams
    from driftless.model.robot import BipedModel
    model = BipedModel(RobotParams(torso_mass=12.3))
    cfg = GaitOptConfig(rounds=(1,), recentre_every=2, seed=4, init_jitter=1e-4)
    a, b = (optimize_library(model, cfg, progress=False) for _ in range(2))
    assert np.array_equal(a.base.alpha, b.base.alpha) and a.betas == b.betas and a.base.hs_aux == b.base.hs_aux
    assert a.robot == model.params and a.provenance["robot_stages"][-1]["robot"] == model.params.to_dict()
    assert a.provenance["targets"]["step_length_m"] == pytest.approx(0.34)


def test_refinement_holds_the_fixed_points_closer(model):
    """refine_library continues from a library with a tighter spread limit and says so."""
    from driftless.gaits import refine_library
    lib = load_library()
    cfg = GaitOptConfig(rounds=(2,), recentre_every=5, extra_rounds=2)
    spread = lambda zs: max(np.linalg.norm(a - b) for a in zs for b in zs)  # noqa: E731
    factor = 0.95 * spread(lib.fixed_points) / cfg.max_fixed_point_spread  # 5 % closer than now
    out = refine_library(model, lib, cfg, factor, progress=False)
    assert out.provenance["refinements"][-1]["spread_factor"] == factor
    assert out.provenance["targets"]["max_fixed_point_spread"] == pytest.approx(factor * cfg.max_fixed_point_spread)
    assert spread(out.fixed_points) <= factor * cfg.max_fixed_point_spread + 1e-6 < spread(lib.fixed_points)
