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


def run_cli(args, cache: Path, timeout: float = TIMEOUT_S) -> Run:
    args = [str(a) for a in args]
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "driftless.cli", *args], cwd=REPO, env=_env(cache),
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
