"""Results stay the same bits across refactors: the JSON of the commands users' scripts read,
captured from the code before the walker/policy rework (issue 26) and compared key by key.

Each case runs the CLI in a fresh process. Wall times are left out; every other number must be
equal to the last bit. Arrays of an execution record (``execute --out``) are compared by the
SHA-256 of their canonical JSON (floats in JSON round-trip exactly), so a change names the key.
``DRIFTLESS_GOLDEN_CAPTURE=name,name`` rewrites those cases of ``tests/data/golden/golden.json``
from the code under test (``all``: every case; do it only when a result is meant to change, and
say why here and in the commit).

Changed on purpose since the capture: ``execute_mujoco`` (issue 30): the MuJoCo walker's loop runs
in C and measures qd exactly instead of by central differences (~1e-9); a stride lands within 1e-8
of the Python loop's, but over the open-loop walk's 65 strides each stride multiplies a difference
by about 60 (a touchdown is found on the 0.5 ms step grid), so the walk is re-captured; and again
when the loop came to measure on MuJoCo's own ``mj_step1`` kinematics (1.5 times faster; a first
stride within 1e-7 of the Python loop's). ``tests/walk/test_mujoco_walker.py`` checks the first
strides against the Python loop's.

Changed on purpose, again (issue 30): the law solves with the mass matrix by its LDL^T factors
instead of a general QR (``control.closed_loop._spd_solve``: 19-23 % fewer operations a call). The
same walks to rounding: ``execute`` and ``execute_replan`` moved by 7e-12 m in drift (of 1.3e-7 m),
``push`` by 1.4e-14 in worst_dz and 2e-11 N s in bound_ns; the MuJoCo open-loop walk, which
amplifies a difference about 60 times a stride, ends 1.3 cm elsewhere after 65 strides (3.018 m of
drift against 3.006 m). Those four cases were re-captured; ``robustness`` holds within its tolerance.

Changed on purpose, a third time (issue 28): on our model the stance ankle-roll torque u3 is now
clipped to the 0.06 m plate the MJCF writes (``control.closed_loop.foot_limited``; MuJoCo's walker
always clipped it), because pushed and perturbed walks leaned on a centre of pressure of up to
0.22 m, a foot the robot lacks. The unpushed walks never reach the limit: ``execute`` and
``execute_replan`` moved by 2e-14 m in drift (rounding of the re-ordered expression). ``push``
(2 N s, 8 x 8, R1) now falls 11 times instead of 7, and the robustness plants' final CoM errors
moved (mean 0.0135 -> 0.0180 m, max 0.0311 -> 0.0259 m): those are the honest numbers, re-captured.
Then the reaction within the step (``control.reaction``, ``[recovery]``, on by default) came:
a measured push re-targets the rest of its step. ``push`` falls 5 times instead of 11 (worst_dz
0.099 -> 0.045 rad/s); the robustness walks (4 trials at 1 N s) all reach the goal as before, by
other walks: 31.5 replans instead of 35.5, final CoM errors mean 0.018 -> 0.038 m, max 0.026 ->
0.119 m. Re-captured; the unpushed cases did not move. Then the reaction came to choose its h_c's
length by the controller's prediction (``[recovery] alternatives``: 0.7, 0.9, 0.4 of the rest of
the step where the model predicts that 0.5 falls in this step or the next): ``push`` falls once
instead of 5 (the backward pushes at 135 and 225 deg and at phase 1/8, and the forward one at the
step's start, are walked off). Re-captured; the robustness case holds as it was, and the unpushed
cases did not move. Then the pick came to move the pushed step's landing too where no h_c length
stands (``[recovery] landing_dx_m``, ``landing_dy_m``) and to prefer a path that keeps theta' above
``min_thetadot_rad_s`` (0.2 rad/s): ``push`` falls none of 64 (the 180 deg push at the step's start
is walked off by a step 0.1 m shorter); recovered_strides 2.70 -> 2.72. Re-captured; the
robustness case (1 N s) and the unpushed cases did not move. Then the pick came to keep the step's own law as its
last candidate, to forecast the next step as the impact steadying would take it (the gait's own
h_c or a longer one), to fall back on the first path that lands where none stands, and
``impact_steps`` went from 2 to 4: ``push`` still falls none of 64 and recovers in the same
2.72 strides, but its worst |z - z*| after the pushed stride is 0.305 rad/s instead of 0.0996 (a
path that stands with less correction within the step). The robustness JSON gained ``falls_at``
(empty here). Both re-captured; the unpushed cases did not move. Then the pick came to prefer a
path that keeps 0.3 rad/s of theta' (``[recovery] prefer_thetadot_rad_s``, the library's own
margin) before one that keeps 0.2: ``push`` still falls none of 64, its worst |z - z*| after the
pushed stride is 0.085 rad/s instead of 0.305, and it recovers in 2.73 strides instead of 2.72.
Re-captured; the robustness case (1 N s) and the unpushed cases did not move. Then the pick came
to put a path whose outputs the model predicts to stay within 0.12 rad of it before one they leave
(``[recovery] max_tracking_error_rad``): ``push`` still falls none of 64, its worst |z - z*| after
the pushed stride is 0.118 rad/s instead of 0.085, and it recovers in 2.72 strides instead of
2.73. Re-captured; the robustness case (1 N s) and the unpushed cases did not move.

Changed on purpose, a fourth time (issue 28): every torque is held within the MJCF motors' 150 N m
on our model, as MuJoCo holds it (``control.closed_loop.motor_limited``, ``[execute]
max_torque_nm``). No walk of these cases reaches the limit; the clip re-orders the compiled
expression, so the walks moved by rounding: ``execute`` and ``execute_replan`` by 3e-12 m in drift
(of 1.3e-7 m), ``drift``'s AWAF figures by 2e-15 m, ``plan``'s poses and tree in their last bits,
``push`` in ``bound_ns`` by 1e-12 N s and in ``worst_dz`` by 6e-11 rad/s (its falls the same); the
MuJoCo open-loop walk, which amplifies a difference
about 60 times a stride, ends elsewhere after 65 strides (3.44 m of drift against 3.02 m).
Re-captured.

Where the integrator itself changed, a key is compared to a stated tolerance instead (``TOLERANT``):
the plants of the robustness study run on the compiled DOP853 of the foreign closed loop since
issue 30 instead of SciPy's DOP853 on Pinocchio (the same method at the same tolerances; the two
agree to 1e-12 in z per stride, tests/walk/test_model_walker.py), which moves the final CoM errors
by about 1e-10 m and nothing else.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden" / "golden.json"
FIG5 = str(ROOT / "environments" / "fig5.toml")
VOLATILE = {"wall_s"}
RECORD_ARRAYS = ("planned_xy", "executed_xy", "path_xy", "drift_m", "z")
PLAN_ARRAYS = ("poses", "z", "primitives", "tree_xy")
TOLERANT = {("robustness", "final_error_m"): 1e-8}  # relative

CASES = {
    "drift": ["drift", "--sequences", "50", "--length", "100", "--seed", "0", "--json"],
    "plan": ["plan", "--env", FIG5, "--out", "{tmp}/plan.json", "--json"],
    "execute": ["execute", "{tmp}/plan.json", "--json", "--out", "{tmp}/exec_full.json"],
    "execute_replan": ["execute", "{tmp}/plan.json", "--replan", "--json", "--out", "{tmp}/exec_replan.json"],
    "push": ["push", "--primitive", "R1", "--impulse-ns", "2", "--json"],
    "robustness": ["robustness", "--env", FIG5, "--trials", "4", "--seed", "0", "--mass-error", "0.05",
                   "--push-ns", "1", "--policy", "replan", "--json"],
    "execute_mujoco": ["execute", "{tmp}/plan.json", "--engine", "mujoco", "--json", "--out",
                       "{tmp}/exec_mujoco.json"],
}
FILES = {"plan": ("plan.json", PLAN_ARRAYS), "execute": ("exec_full.json", RECORD_ARRAYS),
         "execute_replan": ("exec_replan.json", RECORD_ARRAYS), "execute_mujoco": ("exec_mujoco.json", RECORD_ARRAYS)}


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]


def _run(name: str, tmp: Path) -> dict:
    argv = [a.replace("{tmp}", str(tmp)) for a in CASES[name]]
    r = subprocess.run([sys.executable, "-m", "driftless.cli", *argv, "--quiet"], capture_output=True, text=True,
                       timeout=1800, cwd=ROOT)
    assert r.returncode == 0, f"{name}: exit {r.returncode}: {r.stderr[-2000:]}"
    out = {k: v for k, v in json.loads(r.stdout).items() if k not in VOLATILE}
    if name in FILES:
        fname, keys = FILES[name]
        payload = json.loads((tmp / fname).read_text())["payload"]
        out["file"] = {k: _digest(payload[k]) for k in keys} | {
            k: v for k, v in payload.items() if k not in keys and isinstance(v, (bool, int, float, str))}
    return out


def _close(a, b, rtol: float) -> bool:
    """Equal to the bit, or (rtol > 0) numbers within rtol, key by key for tables."""
    if rtol == 0 or a is None or b is None:
        return a == b
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_close(a[k], b[k], rtol) for k in a)
    return abs(a - b) <= rtol * abs(a)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("golden")
    got = {}
    for name in CASES:  # in order: the executions read the plan
        got[name] = _run(name, tmp)
    which = os.environ.get("DRIFTLESS_GOLDEN_CAPTURE")
    if which:
        old = json.loads(GOLDEN.read_text()) if GOLDEN.is_file() else {}
        names = set(CASES) if which == "all" else set(which.split(","))
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(old | {k: v for k, v in got.items() if k in names}, indent=1, sort_keys=True)
                          + "\n")
    return got


@pytest.mark.parametrize("name", list(CASES))
def test_results_are_the_same_bits(results, name):
    want = json.loads(GOLDEN.read_text())[name]
    got = results[name]
    diff = {k: (want.get(k), got.get(k)) for k in set(want) | set(got)
            if not _close(want.get(k), got.get(k), TOLERANT.get((name, k), 0.0))}
    assert not diff, f"{name}: changed keys (golden, now): {diff}"
