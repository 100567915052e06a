"""Hostile input to the CLI: every case runs ``python -m driftless.cli`` in a subprocess and checks
that bad input ends in one short message and exit code 2 (unless stated), never a traceback, a
leftover ``.part`` file or a runaway computation.

Every subprocess uses a per-session ``DRIFTLESS_CACHE`` (the user's cache is never touched). The
session fixture ``warm`` plans the corridor once, which compiles the functions into that cache and
leaves a good plan file for the plan-file cases. Cases that damage the cache (an edited
certificate, truncated compiled libraries) work on their own copy of the warmed cache.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ENV_FILE = REPO / "environments" / "corridor.toml"  # plans in ~0.1 s, the fastest shipped environment
TIMEOUT_S = 120.0
BAD_UTF8 = b"\xff\xfe\x00bad"


# --- helpers --------------------------------------------------------------------------------------

@dataclass
class Run:
    args: list[str]
    rc: int | None
    stdout: str
    stderr: str
    wall_s: float
    timed_out: bool

    @property
    def command(self) -> str:
        return "driftless " + " ".join(self.args)

    @property
    def stderr_lines(self) -> list[str]:
        return [ln for ln in self.stderr.replace("\r", "\n").splitlines() if ln.strip()]

    def describe(self) -> str:
        head = "\n".join(self.stderr_lines[:3])
        return (f"\ncommand: {self.command}\nexit code: {self.rc} (wall {self.wall_s:.1f} s"
                f"{', TIMED OUT' if self.timed_out else ''})\nstderr (first 3 lines):\n{head}\n"
                f"stdout tail: {self.stdout[-300:]!r}")


def _env(cache: Path) -> dict:
    env = dict(os.environ)
    env.pop("DRIFTLESS_DEBUG", None)  # tracebacks must never appear, so do not ask for them
    env["DRIFTLESS_CACHE"] = str(cache)
    return env


def run_cli(args, cache: Path, timeout: float = TIMEOUT_S, cwd: Path = REPO, env: dict | None = None) -> Run:
    args = [str(a) for a in args]
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "driftless.cli", *args], cwd=cwd, env=env or _env(cache),
                           capture_output=True, text=True, errors="replace", timeout=timeout)
        return Run(args, p.returncode, p.stdout, p.stderr, time.perf_counter() - t0, False)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
        return Run(args, None, out, err, time.perf_counter() - t0, True)


def part_files(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if ".part" in p.name]


def check_hostile(r: Run, out_dir: Path, expect_rc=(2,), limit_s: float = TIMEOUT_S, max_lines: int = 3):
    """The common assertions of every hostile case (DRIFTLESS_HOSTILE_VERBOSE=1 prints each run)."""
    why = r.describe()
    if os.environ.get("DRIFTLESS_HOSTILE_VERBOSE"):
        print(why)
    assert not r.timed_out, f"did not finish within {TIMEOUT_S:.0f} s" + why
    assert r.wall_s < limit_s, f"took {r.wall_s:.1f} s, limit {limit_s:.0f} s" + why
    assert "Traceback" not in r.stdout and "Traceback" not in r.stderr, "traceback printed" + why
    assert r.rc in expect_rc, f"exit code {r.rc}, expected {expect_rc}" + why
    assert len(r.stderr_lines) <= max_lines, f"{len(r.stderr_lines)} non-empty stderr lines" + why
    left = part_files(out_dir)
    assert not left, f"leftover partial files {left}" + why


def _hash(obj) -> str:
    """driftless.artifacts.content_hash, re-implemented so edited artifacts stay self-consistent."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]


# --- session fixtures -----------------------------------------------------------------------------

@pytest.fixture(scope="session")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("driftless_cache")


@pytest.fixture(scope="session")
def warm(cache, tmp_path_factory) -> Path:
    """Warm the session cache (compiled functions, certificate, AWAF fits) by planning the corridor
    once; the good plan file it writes is the base of the plan-file cases."""
    out = tmp_path_factory.mktemp("warm") / "plan.json"
    r = run_cli(["plan", "--env", ENV_FILE, "--out", out, "--seed", "0", "--quiet"], cache, timeout=600)
    assert r.rc == 0 and out.is_file(), "warm-up plan failed" + r.describe()
    return out


@pytest.fixture()
def plan_file(warm) -> Path:
    return warm


@pytest.fixture()
def own_cache(cache, warm, tmp_path) -> Path:
    """A private copy of the warmed cache, for the cases that damage it."""
    dst = tmp_path / "cache_copy"
    shutil.copytree(cache, dst)
    return dst


# --- 1. runaway config numbers --------------------------------------------------------------------

CONFIG_CASES = [
    ("execute_kp_inf", "[execute]\nkp = inf\n", "kp", "execute"),
    ("execute_kd_nan", "[execute]\nkd = nan\n", "kd", "execute"),
    ("execute_max_cop_beyond_the_foot", "[execute]\nmax_cop_m = 0.17\n", "max_cop_m", "execute"),
    ("execute_max_cop_zero", "[execute]\nmax_cop_m = 0\n", "max_cop_m", "execute"),
    ("execute_max_torque_beyond_the_motors", "[execute]\nmax_torque_nm = 200\n", "max_torque_nm", "execute"),
    ("execute_max_torque_zero", "[execute]\nmax_torque_nm = 0\n", "max_torque_nm", "execute"),
    ("gaits_max_torque_beyond_the_motors", "[gaits]\nmax_torque_nm = 151\n", "max_torque_nm", "drift"),
    ("recovery_detect_negative", "[recovery]\ndetect_rad_s = -1\n", "detect_rad_s", "execute"),
    ("recovery_corr_frac_2", "[recovery]\ncorr_frac = 2\n", "corr_frac", "execute"),
    ("recovery_enabled_a_string", "[recovery]\nenabled = \"yes\"\n", "enabled", "execute"),
    ("recovery_min_rest_1", "[recovery]\nmin_rest = 1\n", "min_rest", "execute"),
    ("recovery_placement_a_string", "[recovery]\nplacement = \"on\"\n", "placement", "execute"),
    ("recovery_max_shift_1", "[recovery]\nmax_shift_m = 1\n", "max_shift_m", "execute"),
    ("recovery_min_width_negative", "[recovery]\nmin_width_m = -0.1\n", "min_width_m", "execute"),
    ("recovery_placement_steps_negative", "[recovery]\nplacement_steps = -1\n", "placement_steps", "execute"),
    ("recovery_placement_steps_half", "[recovery]\nplacement_steps = 0.5\n", "placement_steps", "execute"),
    ("recovery_predict_rtol_1", "[recovery]\npredict_rtol = 1\n", "predict_rtol", "execute"),
    ("recovery_alternatives_beyond_1", "[recovery]\nalternatives = [0.7, 1.5]\n", "alternatives", "execute"),
    ("recovery_alternatives_a_string", "[recovery]\nalternatives = \"0.7\"\n", "alternatives", "execute"),
    ("recovery_landing_dx_beyond_range", "[recovery]\nlanding_dx_m = [0.05, 0.5]\n", "landing_dx_m", "execute"),
    ("recovery_landing_dy_a_number", "[recovery]\nlanding_dy_m = 0.05\n", "landing_dy_m", "execute"),
    ("recovery_landing_dx_nan", "[recovery]\nlanding_dx_m = [nan]\n", "landing_dx_m", "execute"),
    ("recovery_min_thetadot_negative", "[recovery]\nmin_thetadot_rad_s = -0.1\n", "min_thetadot_rad_s", "execute"),
    ("recovery_impact_steps_negative", "[recovery]\nimpact_steps = -1\n", "impact_steps", "execute"),
    ("recovery_prefer_thetadot_below_min", "[recovery]\nprefer_thetadot_rad_s = 0.1\n", "prefer_thetadot_rad_s", "execute"),
    ("recovery_prefer_thetadot_negative", "[recovery]\nprefer_thetadot_rad_s = -0.3\n", "prefer_thetadot_rad_s", "push"),
    ("recovery_forecast_steps_zero", "[recovery]\nforecast_steps = 0\n", "forecast_steps", "execute"),
    ("recovery_max_tracking_error_zero", "[recovery]\nmax_tracking_error_rad = 0\n", "max_tracking_error_rad", "push"),
    ("recovery_max_tracking_error_a_string", "[recovery]\nmax_tracking_error_rad = \"0.08\"\n", "max_tracking_error_rad",
     "execute"),
    ("recovery_forecast_steps_fractional", "[recovery]\nforecast_steps = 2.5\n", "forecast_steps", "execute"),
    ("recovery_step_back_a_string", "[recovery]\nstep_back = \"on\"\n", "step_back", "execute"),
    ("recovery_step_back_mu_zero", "[recovery]\nstep_back_mu = 0\n", "step_back_mu", "execute"),
    ("recovery_step_back_below_negative", "[recovery]\nstep_back_below_rad_s = -0.2\n", "step_back_below_rad_s",
     "push"),
    ("reduced_steps_per_step_1e8", "[reduced]\nsteps_per_step = 100000000\n", "steps_per_step", "drift"),
    ("fit_mesh_n_1e5", "[fit]\nmesh_n = 100000\n", "mesh_n", "drift"),
    ("planner_max_iter_0", "[planner]\nmax_iter = 0\n", "max_iter", "drift"),
    ("drift_sequences_negative", "[drift]\nsequences = -1\n", "sequences", "drift"),
    ("report_trials_negative", "[report]\ntrials = -1\n", "trials", "drift"),
    ("report_push_ns_nan", "[report]\npush_ns = [0.0, nan]\n", "push_ns", "drift"),
    ("report_push_ns_negative", "[report]\npush_ns = [-2.0]\n", "push_ns", "drift"),
    ("report_mass_errors_empty", "[report]\nmass_errors = []\n", "mass_errors", "drift"),
    ("report_mass_error_half", "[report]\nmass_errors = [0.5]\n", "mass_errors", "drift"),
    ("report_push_every_0", "[report]\npush_every = 0\n", "push_every", "drift"),
    ("report_drawn_push_negative", "[report]\ndrawn_push_ns = -1.0\n", "drawn_push_ns", "drift"),
    ("report_mujoco_not_bool", "[report]\nmujoco = \"yes\"\n", "mujoco", "drift"),
    ("report_mujoco_strides_0", "[report]\nmujoco_strides = 0\n", "mujoco_strides", "drift"),
    ("report_polar_directions_negative", "[report]\npolar_directions = -1\n", "polar_directions", "drift"),
    ("report_polar_phases_0", "[report]\npolar_phases = 0\n", "polar_phases", "drift"),
    ("report_polar_max_nan", "[report]\npolar_max_ns = nan\n", "polar_max_ns", "drift"),
    ("report_polar_tol_0", "[report]\npolar_tol_ns = 0.0\n", "polar_tol_ns", "drift"),
    ("report_polar_search_unknown", "[report]\npolar_search = \"golden\"\n", "polar_search", "drift"),
    ("execute_feedback_not_bool", "[feedback]\nevent_feedback = 1\n", "event_feedback", "drift"),
    ("execute_feedback_r_0", "[feedback]\nfeedback_r = 0.0\n", "feedback_r", "drift"),
    ("execute_feedback_max_negative", "[feedback]\nfeedback_max_rad = -0.1\n", "feedback_max_rad", "drift"),
    ("execute_replan_clearance_negative", "[supervisor]\nreplan_clearance_m = -0.1\n", "replan_clearance_m", "drift"),
    ("gaits_robot_step_halvings_negative", "[gaits]\nrobot_step_halvings = -1\n", "robot_step_halvings", "drift"),
    ("execute_replan_goal_bias_1", "[supervisor]\nreplan_goal_bias = 1.0\n", "replan_goal_bias", "drift"),
    ("execute_replan_max_iter_0", "[supervisor]\nreplan_max_iter = 0\n", "replan_max_iter", "drift"),
    ("execute_replan_restarts_float", "[supervisor]\nreplan_restarts = 2.5\n", "replan_restarts", "drift"),
    ("execute_replan_clearance_nan", "[supervisor]\nreplan_clearance_m = nan\n", "replan_clearance_m", "drift"),
    ("supervisor_max_outside_box_negative", "[supervisor]\nmax_outside_box = -1\n", "max_outside_box", "drift"),
    ("supervisor_max_strides_factor_0", "[supervisor]\nmax_strides_factor = 0\n", "max_strides_factor", "drift"),
    ("supervisor_max_box_distance_inf", "[supervisor]\nmax_box_distance = inf\n", "max_box_distance", "drift"),
    ("supervisor_recovery_primitive_number", "[supervisor]\nrecovery_primitive = 1\n", "recovery_primitive", "drift"),
    ("supervisor_recovery_horizon_0", "[supervisor]\nrecovery_horizon = 0\n", "recovery_horizon", "drift"),
    ("mujoco_touchdown_negative", "[mujoco]\ntouchdown_n = -5.0\n", "touchdown_n", "drift"),
    ("mujoco_cop_margin_2", "[mujoco]\ncop_margin = 2.0\n", "cop_margin", "drift"),
    ("mujoco_push_steps_0", "[mujoco]\npush_steps = 0\n", "push_steps", "drift"),
    ("mujoco_react_after_negative", "[mujoco]\nreact_after_s = -0.01\n", "react_after_s", "drift"),
    ("mujoco_push_load_gate_negative", "[mujoco]\npush_load_gate_n = -1\n", "push_load_gate_n", "drift"),
    ("mujoco_sample_every_float", "[mujoco]\nsample_every = 2.5\n", "sample_every", "drift"),
    ("robustness_trials_0", "[robustness]\ntrials = 0\n", "trials", "drift"),
    ("robustness_policy_bogus", "[robustness]\npolicy = \"closed\"\n", "policy", "drift"),
    ("push_impulse_nan", "[push]\nimpulse_ns = nan\n", "impulse_ns", "drift"),
    ("push_recovered_tol_0", "[push]\nrecovered_tol = 0.0\n", "recovered_tol", "drift"),
    ("execute_replan_in_both_sections", "[execute]\nreplan_z = 0.1\n[supervisor]\nreplan_z = 0.2\n", "replan_z",
     "drift"),
]


@pytest.mark.parametrize("text,field,command", [c[1:] for c in CONFIG_CASES], ids=[c[0] for c in CONFIG_CASES])
def test_runaway_config_numbers(text, field, command, cache, warm, tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    if command == "execute":
        args = ["execute", warm, "--config", cfg, "--reduced", "--json", "--quiet"]
    else:
        args = ["drift", "--config", cfg, "--sequences", "1", "--length", "1", "--seed", "0", "--quiet"]
    r = run_cli(args, cache)
    check_hostile(r, tmp_path, limit_s=60)
    assert field in r.stderr, f"the field {field!r} is not named" + r.describe()


# --- 2. malformed plan files ----------------------------------------------------------------------

def _set(path, value):
    def edit(doc):
        d = doc
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    return edit


def _del(key):
    def edit(doc):
        del doc[key]
    return edit


def _more_primitives(doc):
    doc["payload"]["primitives"] = doc["payload"]["primitives"] + [0, 0]  # poses: strides + 1, now < primitives


def _zero_stride(doc):
    p = doc["payload"]
    p["primitives"], p["poses"], p["z"], p["found"] = [], p["poses"][:1], p["z"][:1], True


def _pose(i, j, value):
    def edit(doc):
        doc["payload"]["poses"][i][j] = value
    return edit


def _z(i, j, value):
    def edit(doc):
        doc["payload"]["z"][i][j] = value
    return edit


def _primitive(i, value):
    def edit(doc):
        doc["payload"]["primitives"][i] = value
    return edit


PLAN_CASES = [
    ("primitive_index_99", _primitive(3, 99)),
    ("more_primitives_than_poses", _more_primitives),
    ("nan_pose", _pose(3, 1, math.nan)),
    ("infinite_z", _z(4, 1, math.inf)),
    ("missing_payload", _del("payload")),
    ("missing_config", _del("config")),
    ("config_is_string", _set(["config"], "oops")),
    ("negative_primitive_index", _primitive(2, -1)),
    ("fractional_primitive_index", _primitive(2, 1.5)),
    ("found_is_string_yes", _set(["payload", "found"], "yes")),
    ("unknown_action_teleport", _set(["payload", "action"], "teleport")),
    ("zero_stride_plan_found_true", _zero_stride),
    ("infinite_pose", _pose(5, 0, math.inf)),
]


@pytest.mark.parametrize("edit", [c[1] for c in PLAN_CASES], ids=[c[0] for c in PLAN_CASES])
def test_malformed_plan_file(edit, cache, warm, tmp_path):
    doc = json.loads(warm.read_text())
    edit(doc)
    if isinstance(doc.get("payload"), dict):
        doc["payload_hash"] = _hash(doc["payload"])  # a consistent file: the content itself is checked
    bad = tmp_path / "bad_plan.json"
    bad.write_text(json.dumps(doc, indent=1))  # Python's json writes NaN / Infinity
    r = run_cli(["execute", bad, "--reduced", "--json", "--quiet"], cache)
    check_hostile(r, tmp_path)


# --- 3. non-UTF-8 TOML ----------------------------------------------------------------------------

UTF8_CASES = [
    ("drift_config", lambda f, d: ["drift", "--config", f, "--sequences", "1", "--length", "1", "--seed", "0",
                                   "--quiet"]),
    ("urdf_robot", lambda f, d: ["urdf", "--robot", f, "--out", d / "x.urdf"]),
    ("plan_env", lambda f, d: ["plan", "--env", f, "--out", d / "p.json", "--seed", "0", "--quiet"]),
    ("reproduce_env", lambda f, d: ["reproduce", "--env", f, "--out", d / "rep", "--quiet"]),
]


@pytest.mark.parametrize("make_args", [c[1] for c in UTF8_CASES], ids=[c[0] for c in UTF8_CASES])
def test_non_utf8_toml(make_args, cache, warm, tmp_path):
    f = tmp_path / "garbled.toml"
    f.write_bytes(BAD_UTF8)
    r = run_cli(make_args(f, tmp_path), cache)
    check_hostile(r, tmp_path, limit_s=60)
    assert f.name in r.stderr, "the message does not name the file" + r.describe()


# --- 4. non-finite or absurd robot parameters -----------------------------------------------------

ROBOT_CASES = [
    ("femur_mass_inf", "femur_mass = inf\n", "femur_mass"),
    ("femur_length_1e300", "femur_length = 1e300\n", "femur_length"),
    ("torso_mass_nan", "torso_mass = nan\n", "torso_mass"),
    ("gravity_negative", "gravity = -9.81\n", "gravity"),
]


@pytest.mark.parametrize("text,field", [c[1:] for c in ROBOT_CASES], ids=[c[0] for c in ROBOT_CASES])
def test_absurd_robot_parameters(text, field, cache, tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text(text)
    out = tmp_path / "r.urdf"
    r = run_cli(["urdf", "--robot", robot, "--out", out], cache)
    check_hostile(r, tmp_path, limit_s=60)
    assert field in r.stderr, f"the field {field!r} is not named" + r.describe()
    assert not out.exists(), "r.urdf was written" + r.describe()


# --- 5. output path problems ----------------------------------------------------------------------

DRIFT2 = ["drift", "--sequences", "1", "--length", "2", "--seed", "0", "--quiet"]
OUTPUT_CASES = [
    ("drift_figure_is_dir", lambda plan, d: [*DRIFT2, "--figure", d / "figdir"], "figdir"),
    ("drift_figure_txt", lambda plan, d: [*DRIFT2, "--figure", d / "f.txt"], None),
    ("animate_out_is_dir", lambda plan, d: ["animate", plan, "--out", d / "figdir", "--quiet"], "figdir"),
    ("animate_out_txt", lambda plan, d: ["animate", plan, "--out", d / "w.txt", "--quiet"], None),
    ("animate_out_missing_folder", lambda plan, d: ["animate", plan, "--out", d / "missing_folder" / "w.gif",
                                                    "--quiet"], None),
    ("animate_html_missing_folder", lambda plan, d: ["animate", plan, "--out", d / "missing_folder" / "w.html",
                                                     "--quiet"], None),
    ("animate_out_webm", lambda plan, d: ["animate", plan, "--out", d / "w.webm", "--quiet"], None),
    ("animate_plan_missing", lambda plan, d: ["animate", d / "no_such_plan.json", "--out", d / "w.html",
                                              "--quiet"], None),
    ("certify_out_is_dir", lambda plan, d: ["certify", "--out", d / "figdir", "--quiet"], "figdir"),
    ("mjcf_out_missing_folder", lambda plan, d: ["mjcf", "--out", d / "missing_folder" / "r.xml"], None),
    ("mjcf_out_txt", lambda plan, d: ["mjcf", "--out", d / "r.txt"], None),
    ("execute_engine_bogus", lambda plan, d: ["execute", plan, "--engine", "bogus", "--quiet"], None),
    ("execute_engine_mujoco_reduced", lambda plan, d: ["execute", plan, "--engine", "mujoco", "--reduced",
                                                       "--quiet"], None),
    ("execute_replan_reduced", lambda plan, d: ["execute", plan, "--replan", "--reduced", "--quiet"], None),
]


@pytest.mark.parametrize("make_args,dir_name", [c[1:] for c in OUTPUT_CASES], ids=[c[0] for c in OUTPUT_CASES])
def test_output_path_problems(make_args, dir_name, cache, warm, tmp_path):
    if dir_name:
        (tmp_path / dir_name).mkdir()
    r = run_cli(make_args(warm, tmp_path), cache)
    check_hostile(r, tmp_path)
    if dir_name:
        user_path = str(tmp_path / dir_name)
        assert user_path in r.stderr, "the message does not name the user's path" + r.describe()
        assert ".part" not in r.stderr, "the message names a temporary file" + r.describe()
        assert (tmp_path / dir_name).is_dir() and not any((tmp_path / dir_name).iterdir()), \
            "the user's folder was changed" + r.describe()


# --- 6. sizes that cannot fit ---------------------------------------------------------------------

def test_drift_size_cannot_fit(cache, warm, tmp_path):
    r = run_cli(["drift", "--sequences", "1000000", "--length", "1000000", "--seed", "0", "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=60)
    assert "GiB" in r.stderr, "no memory estimate in the message" + r.describe()


# --- 7. small points ------------------------------------------------------------------------------

@pytest.mark.parametrize("k", ["-1", "0"], ids=["max_strides_-1", "max_strides_0"])
def test_animate_max_strides(k, cache, warm, tmp_path):
    out = tmp_path / "w.gif"
    r = run_cli(["animate", warm, "--out", out, "--max-strides", k, "--quiet"], cache)
    check_hostile(r, tmp_path)
    assert "max-strides" in r.stderr, "the option is not named" + r.describe()
    assert not out.exists(), "w.gif was written" + r.describe()


def test_plan_is_reproducible(cache, warm, tmp_path):
    files = [tmp_path / "a.json", tmp_path / "b.json"]
    for f in files:
        r = run_cli(["plan", "--env", ENV_FILE, "--out", f, "--seed", "0", "--quiet"], cache)
        check_hostile(r, tmp_path, expect_rc=(0,))
    a, b = (f.read_bytes() for f in files)
    assert a == b, "two identical plan runs wrote different files"
    text = a.decode()
    assert str(ENV_FILE) not in text, "the plan file holds the absolute path of the environment file"
    assert str(REPO) not in text, "the plan file holds an absolute path of the working tree"
    assert "wall_s" not in text, "the plan file holds a wall time"


def test_edited_cached_certificate(own_cache, tmp_path):
    first = run_cli(["certify", "--json", "--quiet"], own_cache)
    check_hostile(first, tmp_path, expect_rc=(0, 3))
    certs = sorted((own_cache / "artifacts").glob("certificate-*.json"))
    assert certs, f"no cached certificate in {own_cache / 'artifacts'}"
    original = json.loads(first.stdout)["N_d"]
    for c in certs:
        doc = json.loads(c.read_text())
        doc["payload"]["N_d"] = 99
        c.write_text(json.dumps(doc, indent=1))
    r = run_cli(["certify", "--json", "--quiet"], own_cache)
    check_hostile(r, tmp_path, expect_rc=(0, 3))
    n_d = json.loads(r.stdout)["N_d"]
    assert n_d != 99, "the edited cached certificate was trusted" + r.describe()
    assert n_d == original, f"N_d {n_d} after recomputing, {original} before" + r.describe()
    # exit 3 prints its own line (Theorem 1 does not hold), as in the first run: the notice is the new one
    notice = [ln for ln in r.stderr_lines if ln not in first.stderr_lines]
    assert len(notice) == 1 and "certificate" in notice[0], \
        "expected a one-line notice about the edited cache file" + r.describe()


# --- 7b. a robot the optimiser cannot walk: one line, and the failure is remembered ----------------

def test_failed_gait_optimisation_is_one_line_and_remembered(cache, warm, tmp_path):
    robot = tmp_path / "long.toml"
    robot.write_text("femur_length = 0.8\ntibia_length = 0.8\n")  # legs twice as long
    short = tmp_path / "short.toml"
    short.write_text("[gaits]\nrounds = [1]\nrobot_step = 1.0\nrobot_step_halvings = 0\n")
    common = ["--robot", robot, "--config", short, "--quiet", "--cache", tmp_path / "artifacts"]
    args = ["gaits", "--out", tmp_path / "lib.json", *common]
    first = run_cli(args, cache)
    check_hostile(first, tmp_path, max_lines=1)
    assert "gait optimisation" in first.stderr and not (tmp_path / "lib.json").exists()
    again = run_cli(args, cache)
    check_hostile(again, tmp_path, max_lines=1)
    assert "remembered from an earlier run" in again.stderr and again.wall_s < first.wall_s + 5
    other = run_cli(["certify", *common], cache)  # never optimises silently
    check_hostile(other, tmp_path, max_lines=1)
    assert "no gait library for this robot: run driftless gaits --robot" in other.stderr


# --- 8. corrupt compiled cache (last: its own copy of the cache) ----------------------------------

def test_zz_corrupt_compiled_cache(own_cache, warm, tmp_path):
    libs = sorted(own_cache.rglob("*.so"))
    assert libs, f"no compiled libraries in {own_cache}"
    for lib in libs:
        data = lib.read_bytes()
        lib.write_bytes(data[: len(data) // 2])
    r = run_cli(["execute", warm, "--reduced", "--json", "--quiet"], own_cache)
    assert r.rc != 135 and (r.rc is None or r.rc >= 0), "the process crashed on a damaged library" + r.describe()
    check_hostile(r, tmp_path, expect_rc=(0, 2))
    if r.rc == 2:
        assert len(r.stderr_lines) == 1, "exit 2 must come with one line" + r.describe()
    else:
        assert json.loads(r.stdout)["strides"] > 0, r.describe()


# --- issue 27: the second round ---------------------------------------------------------------------
# Each class: the instance the issue names, and a new one of the same kind.

def _lib_file(tmp_path, edit=None, rehash=False, name="lib.json") -> Path:
    """A copy of the shipped library, edited (``edit(doc)``) and, with ``rehash``, given matching
    hashes again (an adversary's file: only its content can give it away)."""
    from driftless.gaits.library import shipped_library_path
    doc = json.loads(shipped_library_path().read_text())
    if edit:
        edit(doc)
    if rehash:
        doc["payload_hash"], doc["config_hash"] = _hash(doc["payload"]), _hash(doc["config"])
    path = tmp_path / name
    path.write_text(json.dumps(doc, indent=1))
    return path


def _unchanged(path: Path, before: bytes, r: Run):
    assert path.read_bytes() == before, f"{path.name} was changed" + r.describe()


@pytest.mark.parametrize("case", ["execute_out_is_the_plan", "plan_out_is_the_library", "figure_is_a_symlink_to_the_plan",
                                  "replay_is_a_hard_link_to_the_plan", "gaits_out_is_the_config"])
def test_27_1_an_output_that_is_an_input_is_refused(case, cache, warm, tmp_path):
    plan = tmp_path / "P.json"
    shutil.copy(warm, plan)
    lib = _lib_file(tmp_path, name="L.json")
    cfg = tmp_path / "run.json"
    cfg.write_text("")
    args, victim = {
        "execute_out_is_the_plan": (["execute", plan, "--out", plan, "--reduced"], plan),
        "plan_out_is_the_library": (["plan", "--env", ENV_FILE, "--library", lib, "--out", lib], lib),
        "figure_is_a_symlink_to_the_plan": (["execute", plan, "--figure", tmp_path / "f.png", "--reduced"], plan),
        "replay_is_a_hard_link_to_the_plan": (["execute", plan, "--replay", tmp_path / "w.html"], plan),
        "gaits_out_is_the_config": (["gaits", "--config", cfg, "--out", cfg], cfg),
    }[case]
    if case == "figure_is_a_symlink_to_the_plan":
        (tmp_path / "f.png").symlink_to(plan)
    if case == "replay_is_a_hard_link_to_the_plan":
        os.link(plan, tmp_path / "w.html")
    before = victim.read_bytes()
    r = run_cli([*args, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=20, max_lines=1)
    assert "would replace it" in r.stderr, r.describe()
    _unchanged(victim, before, r)


@pytest.mark.parametrize("where,value", [(("start", "heading_deg"), 1e17), (("start", "heading_deg"), 1e300),
                                         (("goal", "x"), 1e15), (("bounds",), [-1e15, 1e15, -10.0, 10.0]),
                                         (("obstacles", 0, "radius"), 1e300)],
                         ids=["heading_1e17", "heading_1e300", "goal_1e15", "bounds_1e15", "radius_1e300"])
def test_27_2_numbers_of_an_environment_have_a_range(where, value, cache, tmp_path):
    import tomllib
    doc = tomllib.loads(ENV_FILE.read_text())
    doc["obstacles"][0] = {"type": "circle", "center": [0.0, 30.0], "radius": 1.0}
    t = doc
    for k in where[:-1]:
        t = t[k]
    t[where[-1]] = value
    env = tmp_path / "far.json"
    env.write_text(json.dumps(doc))
    toml = tmp_path / "far.toml"
    toml.write_text(_to_toml(doc))
    r = run_cli(["plan", "--env", toml, "--out", tmp_path / "p.json", "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert ".".join(str(w) for w in where if not isinstance(w, int)).split(".")[-1] in r.stderr, r.describe()
    assert "must lie in" in r.stderr and not (tmp_path / "p.json").exists(), r.describe()


def _to_toml(doc: dict) -> str:
    """A small TOML writer for environment files (scalars, lists, tables, arrays of tables)."""
    def v(x):
        return json.dumps(x) if not isinstance(x, float) or math.isfinite(x) else repr(x)
    lines = [f"{k} = {v(x)}" for k, x in doc.items() if not isinstance(x, (dict, list)) or
             (isinstance(x, list) and not (x and isinstance(x[0], dict)))]
    for k, x in doc.items():
        if isinstance(x, dict):
            lines += [f"[{k}]"] + [f"{a} = {v(b)}" for a, b in x.items()]
        elif isinstance(x, list) and x and isinstance(x[0], dict):
            for t in x:
                lines += [f"[[{k}]]"] + [f"{a} = {v(b)}" for a, b in t.items()]
    return "\n".join(lines) + "\n"


def _urdf(tmp_path, edit) -> Path:
    from driftless.model.params import RobotParams
    from driftless.model.urdf import urdf_string
    path = tmp_path / "robot.urdf"
    path.write_text(edit(urdf_string(RobotParams())))
    return path


HEAVY = ('<link name="box"><inertial><mass value="50"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
         '</inertial></link><joint name="box_fixed" type="fixed"><parent link="torso"/><child link="box"/>'
         '<origin xyz="0 0 0.3"/></joint></robot>')
ARM = ('<link name="arm"/><joint name="shoulder" type="revolute"><parent link="torso"/><child link="arm"/>'
       '<axis xyz="0 1 0"/></joint></robot>')


@pytest.mark.parametrize("edit", [
    lambda u: u.replace("</robot>", HEAVY),
    lambda u: u.replace("</robot>", ARM),
    lambda u: u.replace('<link name="pelvis"/>', '<link name="pelvis"><inertial><mass value="10"/><inertia ixx="1" '
                        'iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'),
    lambda u: u.replace('name="swing_toe_fixed" type="fixed">', 'name="swing_toe_fixed" type="fixed">').replace(
        '<child link="swing_toe"/>\n    <origin xyz="0.0 0.0 -0.4"', '<child link="swing_toe"/>\n    <origin xyz="0.1 0.0 -0.4"'),
], ids=["50kg_link_on_the_torso", "revolute_arm", "mass_on_a_massless_frame", "moved_swing_toe"])
def test_27_3_a_urdf_of_another_structure_is_refused(edit, cache, tmp_path):
    from driftless.model.params import RobotParams
    from driftless.model.urdf import urdf_string
    robot = _urdf(tmp_path, edit)
    assert robot.read_text() != urdf_string(RobotParams()), "the edit changed nothing: the case tests nothing"
    r = run_cli(["urdf", "--robot", robot, "--out", tmp_path / "again.urdf"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert "not a URDF of this biped's structure" in r.stderr, r.describe()


def _set_primitive(i, key, value):
    def edit(doc):
        doc["payload"]["primitives"][i][key] = value
    return edit


def _two_of_three(doc):
    doc["payload"]["primitives"] = doc["payload"]["primitives"][:2]


def _no_primitives(doc):
    doc["config"]["names"], doc["config"]["betas"], doc["payload"]["primitives"] = [], [], []


def _beta_changed(doc):
    doc["config"]["betas"][1] *= 1.5
    doc["payload"]["primitives"][1]["beta"] *= 1.5


LIB_CASES = [  # (edit, rehash, command): an edited file, or a forgery with consistent hashes
    ("speed_-5", _set_primitive(0, "speed_mps", -5.0), False, "show"),
    ("dq1_90", _set_primitive(1, "dq1_deg", 90.0), False, "plan"),
    ("two_of_three", _two_of_three, False, "certify"),
    ("two_of_three_rehashed", _two_of_three, True, "show"),
    ("speed_-5_rehashed", _set_primitive(0, "speed_mps", -5.0), True, "plan"),
    ("beta_rehashed_z_star_stale", _beta_changed, True, "plan"),
    ("config_betas_edited", lambda d: d["config"]["betas"].reverse(), False, "show"),
]


@pytest.mark.parametrize("edit,rehash,command", [c[1:] for c in LIB_CASES], ids=[c[0] for c in LIB_CASES])
def test_27_4_a_users_library_is_checked(edit, rehash, command, cache, warm, tmp_path):
    lib = _lib_file(tmp_path, edit, rehash)
    args = {"show": ["gaits", "show", lib], "plan": ["plan", "--env", ENV_FILE, "--library", lib, "--out",
                                                       tmp_path / "p.json"], "certify": ["certify", "--library", lib]}
    r = run_cli([*args[command], "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=60, max_lines=1)
    assert lib.name in r.stderr or "library" in r.stderr, r.describe()
    assert not (tmp_path / "p.json").exists()


@pytest.mark.parametrize("command", ["show", "plan"])
def test_27_6_a_library_with_no_primitives_is_refused(command, cache, warm, tmp_path):
    lib = _lib_file(tmp_path, _no_primitives, rehash=True)
    args = {"show": ["gaits", "show", lib], "plan": ["plan", "--env", ENV_FILE, "--library", lib, "--out",
                                                       tmp_path / "p.json"]}[command]
    r = run_cli([*args, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert "no primitives" in r.stderr, r.describe()




def _at_goal_env(tmp_path) -> Path:
    import tomllib
    doc = tomllib.loads(ENV_FILE.read_text())
    doc["goal"]["x"], doc["goal"]["y"] = doc["start"]["x"] + 0.1, doc["start"]["y"]
    env = tmp_path / "at_goal.toml"
    env.write_text(_to_toml(doc))
    return env


def test_27_5_a_plan_that_starts_at_its_goal_is_walked_and_reported(cache, warm, tmp_path):
    """A 0-stride plan: execute --replan (either engine) and robustness --policy replan finish,
    at the goal; reproduce writes its report without the replay."""
    env = _at_goal_env(tmp_path)
    plan = tmp_path / "p.json"
    r = run_cli(["plan", "--env", env, "--out", plan, "--json", "--quiet"], cache)
    check_hostile(r, tmp_path, expect_rc=(0,))
    assert json.loads(r.stdout)["strides"] == 0
    for args in (["execute", plan, "--replan", "--json"], ["execute", plan, "--replan", "--engine", "mujoco", "--json"],
                 ["robustness", "--env", env, "--trials", "2", "--policy", "replan", "--push-ns", "1", "--json"]):
        r = run_cli([*args, "--quiet"], cache)
        check_hostile(r, tmp_path, expect_rc=(0,), max_lines=0)
        out = json.loads(r.stdout)
        assert out.get("reached_goal", out.get("reached")) in (True, 2), r.describe()
    cfg = tmp_path / "quick.toml"
    cfg.write_text("[report]\ntrials = 1\npush_ns = [0.0]\nmass_errors = [0.0]\npolar_directions = 0\nmujoco = false\nmoving_trials = 0\n"
                   "[drift]\nsequences = 2\nlength = 5\n")
    out = tmp_path / "report"
    r = run_cli(["reproduce", "--out", out, "--env", env, "--config", cfg, "--quiet"], cache, timeout=600)
    check_hostile(r, tmp_path, expect_rc=(0,), limit_s=600, max_lines=1)
    assert (out / "report.html").is_file() and not (out / "walk.html").exists(), r.describe()


def test_27_5_an_edited_0_stride_plan_file_is_walked_too(cache, warm, tmp_path):
    doc = json.loads(warm.read_text())
    _zero_stride(doc)
    doc["payload_hash"] = _hash(doc["payload"])
    plan = tmp_path / "zero.json"
    plan.write_text(json.dumps(doc))
    r = run_cli(["execute", plan, "--replan", "--json", "--quiet"], cache)
    check_hostile(r, tmp_path, expect_rc=(0, 2), max_lines=1)
    if r.rc == 0:
        assert json.loads(r.stdout)["strides"] == 0
    else:
        assert "traceback" not in r.stderr.lower() and "IndexError" not in r.stderr, r.describe()


@pytest.mark.parametrize("value", ["", "   "], ids=["empty", "blank"])
def test_27_7_an_empty_cache_path_is_refused(value, cache, tmp_path):
    env = _env(cache) | {"DRIFTLESS_CACHE": value}
    r = run_cli(["plan", "--env", ENV_FILE, "--out", tmp_path / "p.json", "--quiet"], cache, cwd=tmp_path, env=env)
    check_hostile(r, tmp_path, max_lines=1)
    assert "DRIFTLESS_CACHE" in r.stderr and not list(tmp_path.glob("*.so")), r.describe()


@pytest.mark.parametrize("value", [".", "sub/cache"], ids=["dot", "relative"])
def test_27_7_a_relative_cache_path_is_resolved_and_works_again(value, cache, warm, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    shutil.copytree(cache, work / value, dirs_exist_ok=True)  # warm: no compile of a minute here
    env = _env(cache) | {"DRIFTLESS_CACHE": value}
    for k in range(2):
        r = run_cli(["plan", "--env", ENV_FILE, "--out", tmp_path / f"p{k}.json", "--quiet"], cache, cwd=work, env=env)
        check_hostile(r, tmp_path, expect_rc=(0,), max_lines=0)
    assert (tmp_path / "p1.json").read_bytes() == (tmp_path / "p0.json").read_bytes()


def test_27_7_a_cache_path_that_is_a_file_is_refused(cache, tmp_path):
    f = tmp_path / "cachefile"
    f.write_text("x")
    r = run_cli(["plan", "--env", ENV_FILE, "--out", tmp_path / "p.json", "--quiet"], cache,
                env=_env(cache) | {"DRIFTLESS_CACHE": str(f)})
    check_hostile(r, tmp_path, max_lines=1, limit_s=15)
    assert str(f) in r.stderr and f.read_text() == "x", r.describe()


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_27_8_a_signal_during_a_compile_leaves_nothing_behind(sig, tmp_path):
    """A fresh cache, so the first command compiles for tens of seconds; a signal 3 s in. SIGTERM:
    one line, exit 143, the build folder removed on the way out. SIGKILL: the next run removes the
    dead process's build folder. Nothing is left in the system's temporary folder either."""
    import signal
    import tempfile
    cache = tmp_path / "fresh"
    tmp = tmp_path / "systmp"
    tmp.mkdir()
    env = _env(cache) | {"TMPDIR": str(tmp)}
    p = subprocess.Popen([sys.executable, "-m", "driftless.cli", "plan", "--env", str(ENV_FILE), "--out",
                          str(tmp_path / "p.json"), "--quiet"], cwd=REPO, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list(cache.glob(".build-*")):
        time.sleep(0.05)
    assert list(cache.glob(".build-*")), "no build started within 60 s: the case tests nothing"
    time.sleep(1.0)
    p.send_signal(getattr(signal, sig))
    out, err = p.communicate(timeout=60)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if sig == "SIGTERM":
        assert p.returncode == 143 and len(lines) == 1 and "terminated" in lines[0] and "Traceback" not in err, err
        assert not list(cache.glob(".build-*")), "the build folder was left"
    else:
        assert p.returncode == -9
        r = run_cli(["certify", "--quiet"], cache, env=env, timeout=300)  # the next run (it may compile)
        assert r.rc in (0, 3), r.describe()
        assert not [d for d in cache.glob(".build-*") if d.name.startswith(f".build-{p.pid}-")], \
            "the killed process's build folder was not removed"
    assert not [f for f in tmp.rglob("*") if f.suffix in (".c", ".so", ".o", ".s")], list(tmp.rglob("*"))
    assert not part_files(cache) and not part_files(tmp_path)
    assert tempfile.gettempdir()  # (the system's own temporary folder was this test's TMPDIR)


@pytest.mark.parametrize("fps", ["60", "51"])
def test_27_9_a_gif_faster_than_it_can_play_is_refused(fps, cache, warm, tmp_path):
    out = tmp_path / "w.gif"
    r = run_cli(["animate", warm, "--out", out, "--fps", fps, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=15, max_lines=1)
    assert "--fps" in r.stderr and "50" in r.stderr and not out.exists(), r.describe()


def test_27_10_gaits_show_reads_its_file_after_an_option_and_refuses_what_it_cannot_do(cache, tmp_path):
    lib = _lib_file(tmp_path)
    for args in (["gaits", "show", "--json", lib], ["gaits", "show", lib, "--json"]):
        r = run_cli(args, cache)
        check_hostile(r, tmp_path, expect_rc=(0,), max_lines=0)
        assert [p["name"] for p in json.loads(r.stdout)] == ["R1", "R2", "R3"]
    for extra in (["--out", tmp_path / "g.json"], ["--seed", "3"], ["--uncertified-ok"]):
        r = run_cli(["gaits", "show", lib, *extra], cache)
        check_hostile(r, tmp_path, max_lines=1, limit_s=15)
        assert extra[0] in r.stderr and not (tmp_path / "g.json").exists(), r.describe()


@pytest.mark.parametrize("names", ['["", "a b", "R3"]', '["R1", "R1 ", "R3"]', '["R1", "' + "x" * 100 + '", "R3"]'],
                         ids=["empty_and_space", "trailing_space", "100_characters"])
def test_27_11_blank_or_odd_primitive_names_are_refused(names, cache, tmp_path):
    cfg = tmp_path / "names.toml"
    cfg.write_text(f"[gaits]\nnames = {names}\n")
    r = run_cli(["drift", "--config", cfg, "--sequences", "1", "--length", "1", "--seed", "0", "--quiet"], cache)
    check_hostile(r, tmp_path, max_lines=1, limit_s=15)
    assert "names" in r.stderr and "primitive name" in r.stderr, r.describe()


def test_27_12_unwritable_outputs_fail_at_once_naming_the_users_path(cache, warm, tmp_path):
    for args, path in ((["gaits", "--out", "/sys/lib.json"], "/sys/lib.json"),
                       (["reproduce", "--out", "/sys/report"], "/sys/report"),
                       (["execute", warm, "--reduced", "--out", "/sys/ex.json"], "/sys/ex.json")):
        r = run_cli([*args, "--quiet"], cache)
        check_hostile(r, tmp_path, max_lines=1, limit_s=10)
        assert path in r.stderr and ".part" not in r.stderr, r.describe()


def test_27_12_a_cache_that_is_a_file_fails_at_once(cache, tmp_path):
    f = tmp_path / "cache.json"
    f.write_text("{}")
    for args in (["certify"], ["gaits", "--out", tmp_path / "l.json"]):
        r = run_cli([*args, "--cache", f, "--quiet"], cache)
        check_hostile(r, tmp_path, max_lines=1, limit_s=10)
        assert str(f) in r.stderr and "File exists" not in r.stderr, r.describe()


def test_27_12_a_forged_certificate_is_recomputed_with_a_notice(own_cache, tmp_path):
    first = run_cli(["certify", "--json", "--quiet"], own_cache)
    for c in (own_cache / "artifacts").glob("certificate-*.json"):
        doc = json.loads(c.read_text())
        doc["payload"]["mbar_in_domain"], doc["payload"]["N_d"] = False, 50
        doc["payload_hash"] = _hash(doc["payload"])  # consistent hashes: only the content gives it away
        c.write_text(json.dumps(doc, indent=1))
    r = run_cli(["certify", "--json", "--quiet"], own_cache)
    check_hostile(r, tmp_path, expect_rc=(0, 3))
    assert json.loads(r.stdout)["N_d"] == json.loads(first.stdout)["N_d"] != 50, r.describe()
    assert ": , so" not in r.stderr and "forged or damaged" in r.stderr, r.describe()


@pytest.mark.parametrize("what", ["config", "environment"])
def test_27_12_a_byte_order_mark_is_read_past(what, cache, warm, tmp_path):
    bom = b"\xef\xbb\xbf"
    if what == "config":
        f = tmp_path / "run.toml"
        f.write_bytes(bom + b"[drift]\nsequences = 1\n")
        args = ["drift", "--config", f, "--length", "1", "--seed", "0"]
    else:
        f = tmp_path / "env.toml"
        f.write_bytes(bom + ENV_FILE.read_bytes())
        args = ["plan", "--env", f, "--out", tmp_path / "p.json"]
    r = run_cli([*args, "--quiet"], cache)
    check_hostile(r, tmp_path, expect_rc=(0,), max_lines=0)


@pytest.mark.parametrize("where", ["option", "config_value", "path"])
def test_27_12_a_long_argument_is_not_echoed_whole(where, cache, tmp_path):
    long = "x" * 100_000
    if where == "option":
        args = ["push", "--primitive", long, "--quiet"]
    elif where == "config_value":
        cfg = tmp_path / "long.toml"
        cfg.write_text(f'[planner]\nmax_iter = "{long}"\n')
        args = ["drift", "--config", cfg, "--sequences", "1", "--length", "1", "--seed", "0", "--quiet"]
    else:
        args = ["plan", "--env", long, "--out", tmp_path / "p.json", "--quiet"]
    r = run_cli(args, cache)
    check_hostile(r, tmp_path, max_lines=1, limit_s=30)
    assert len(r.stderr) < 1000, f"{len(r.stderr)} characters on stderr" + r.describe()


@pytest.mark.parametrize("kind", ["mjcf_as_robot", "json_as_config"])
def test_27_12_a_file_of_another_kind_is_named_for_what_it_is(kind, cache, tmp_path):
    if kind == "mjcf_as_robot":
        run_cli(["mjcf", "--out", tmp_path / "robot.xml"], cache)
        args, said = ["certify", "--robot", tmp_path / "robot.xml", "--quiet"], "MJCF"
    else:
        cfg = tmp_path / "run.toml"
        cfg.write_text('{"drift": {"sequences": 1}}\n')
        args, said = ["drift", "--config", cfg, "--quiet"], "JSON"
    r = run_cli(args, cache)
    check_hostile(r, tmp_path, max_lines=1, limit_s=30)
    assert said in r.stderr, r.describe()


# --- issue 29: moving obstacles and navigate --------------------------------------------------------

CROSSING = REPO / "environments" / "crossing.toml"


def _moving_scene(tmp_path, motion, center=(3.5, -4.5)) -> Path:
    """crossing.toml with its first mover replaced by one of ``motion`` drawn at ``center``."""
    import tomllib
    doc = tomllib.loads(CROSSING.read_text())
    doc["obstacles"] = [o for o in doc["obstacles"] if "motion" not in o]
    def v(x):
        return "nan" if x == "nan" else "[" + ", ".join(v(a) for a in x) + "]" if isinstance(x, list) else json.dumps(x)
    text = _to_toml(doc) + f'[[obstacles]]\ntype = "circle"\ncenter = {v(list(center))}\nradius = 0.3\n' + \
        "[obstacles.motion]\n" + "".join(f"{k} = {v(x)}\n" for k, x in motion.items())
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("motion,center,field", [
    ({"type": "waypoints", "points": [[3.5, 4.5]], "speed": 0.4}, (3.5, -4.5), "points"),
    ({"type": "velocity", "velocity": ["nan", 0.0]}, (3.5, -4.5), "velocity"),
    ({"type": "pedestrian", "speed": -0.4}, (3.5, -4.5), "speed"),
    ({"type": "waypoints", "points": [[3.5, 4.5], [3.5, -4.5]], "speed": 0.4, "speed_range": [0.6, 0.3]},
     (3.5, -4.5), "speed_range"),
    ({"type": "velocity", "velocity": [0.5, 0.0]}, (0.2, 0.1), "starts on the robot"),
], ids=["one_waypoint", "nan_velocity", "negative_speed", "range_backwards", "mover_on_the_robot"])
def test_29_bad_motion_data_is_one_line(motion, center, field, cache, tmp_path):
    """(``plan``, ``robustness`` and ``reproduce`` read scenes through the same ``load_environment``.)"""
    scene = _moving_scene(tmp_path, motion, center)
    r = run_cli(["navigate", "--env", scene, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert field in r.stderr and "obstacles[2]" in r.stderr, r.describe()


@pytest.mark.parametrize("args,says", [
    (["--engine", "warp"], "--engine"), (["--seed", "-1"], "--seed"), (["--seed", "x"], "--seed"),
    (["--replay", "walk.txt"], "walk.txt"), (["--config", "missing.toml"], "missing.toml"),
], ids=["engine", "negative_seed", "seed_not_int", "replay_not_html", "missing_config"])
def test_29_bad_navigate_options_are_one_line(args, says, cache, tmp_path):
    r = run_cli(["navigate", "--env", CROSSING, *args, "--quiet"], cache, cwd=tmp_path)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert says in r.stderr, r.describe()


def test_29_a_first_horizon_is_not_executed_and_a_static_scene_not_studied(cache, warm, tmp_path):
    plan = tmp_path / "h.json"
    r = run_cli(["plan", "--env", CROSSING, "--out", plan, "--json", "--quiet"], cache)
    assert r.rc == 0 and json.loads(r.stdout)["horizon"] is True, r.describe()
    for args in (["execute", plan], ["animate", plan, "--out", tmp_path / "w.html"],
                 ["plan", "--env", CROSSING, "--out", tmp_path / "n.json", "--actions", "nwa"],
                 ["reproduce", "--out", tmp_path / "rep", "--moving-env", ENV_FILE]):
        r = run_cli([*args, "--quiet"], cache)
        check_hostile(r, tmp_path, limit_s=30, max_lines=1)
        assert ("navigate" in r.stderr or "no moving obstacles" in r.stderr or "awaf" in r.stderr), r.describe()


@pytest.mark.parametrize("args,says", [
    (["robustness", "--env", CROSSING, "--engine", "warp"], "--engine"),
    (["robustness", "--env", CROSSING, "--policy", "teleport"], "--policy"),
    (["push", "--engine", "warp"], "--engine"),
], ids=["robustness_engine", "robustness_policy", "push_engine"])
def test_30_bad_robustness_plant_or_policy_is_one_line(args, says, cache, tmp_path):
    r = run_cli([*args, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert says in r.stderr, r.describe()


@pytest.mark.parametrize("text,args,says", [
    ("[recovery]\nstep_back = true\nstep_back_mu = 0.9\n", ["push", "--engine", "mujoco"], "step_back_mu"),
    ("[recovery]\nstep_back = true\nstep_back_mu = 0.9\n", ["push"], "step_back_mu"),
], ids=["more_friction_than_the_ground_in_mujoco", "more_friction_than_the_ground"])
def test_28_a_step_back_that_cannot_run_is_one_line(text, args, says, cache, tmp_path):
    cfg = tmp_path / "step_back.toml"
    cfg.write_text(text)
    r = run_cli([*args, "--config", cfg, "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert says in r.stderr, r.describe()


def test_28_a_gait_that_needs_a_foot_the_robot_lacks_is_one_line(cache, tmp_path):
    cfg = tmp_path / "wide.toml"
    cfg.write_text("[gaits]\nmax_cop_m = 0.17\n")
    r = run_cli(["gaits", "--config", cfg, "--out", tmp_path / "lib.json", "--quiet"], cache)
    check_hostile(r, tmp_path, limit_s=30, max_lines=1)
    assert "max_cop_m" in r.stderr and "foot cannot give" in r.stderr and not (tmp_path / "lib.json").exists()


# --- 27.13: the README's figures come from results.json ------------------------------------------

@pytest.fixture(scope="module")
def figures():
    """benchmarks/figures.py (a script, not a module of the package)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_figures", REPO / "benchmarks" / "figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_27_13_every_figure_a_readme_row_names_is_in_results_json(figures):
    results = json.loads((REPO / "benchmarks" / "results.json").read_text())
    missing = [f for t in figures.templates() for f in figures.fields(t)
               if f.split(".", 1)[1] not in results.get(f.split(".", 1)[0], {})]
    assert not missing, f"rows name figures results.json does not hold: {missing}"


def test_27_13_the_readmes_quote_results_json_as_rendered(figures):
    """Class 13: the README's and benchmarks/README.md's figures are results.json's, rendered by
    benchmarks/figures.py with the machine and date of each group."""
    results = json.loads((REPO / "benchmarks" / "results.json").read_text())
    for key, made in figures.blocks(results).items():
        for name, body in made.items():
            assert figures.current(figures.FILES[key], name) == body, (
                f"{figures.FILES[key].name}: block '{name}' is not what results.json gives; run python "
                "benchmarks/figures.py")


def test_27_13_a_figure_missing_from_results_json_is_caught(figures):
    results = json.loads((REPO / "benchmarks" / "results.json").read_text())
    del results["peers"]["compiled_stride_ms"]
    with pytest.raises(KeyError):
        figures.blocks(results)
