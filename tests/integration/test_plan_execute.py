"""Planning with the robot's actions and executing plans on its dynamics (issue 6), via the CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest

from driftless.arc import advance
from driftless.planning import Environment, PolygonObstacle

SMALL = """
name = "small"
bounds = [-2.0, 8.0, -4.0, 4.0]
robot_radius = 0.3
[start]
x = 0.0
y = 0.0
heading_deg = 0.0
[goal]
x = 5.0
y = 1.5
tolerance = 0.5
[[obstacles]]
type = "polygon"
points = [[2.0, -0.6], [2.6, -0.6], [2.6, 0.8], [2.0, 0.8]]
"""


@pytest.fixture(scope="module")
def small_env():
    return Environment(name="small", bounds=(-2.0, 8.0, -4.0, 4.0), robot_radius=0.3, start=(0.0, 0.0),
                       heading_deg=0.0, goal=(5.0, 1.5), tolerance=0.5,
                       obstacles=(PolygonObstacle(((2.0, -0.6), (2.6, -0.6), (2.6, 0.8), (2.0, 0.8))),))


def test_awaf_plan_chain_and_dwell(pipe, small_env):
    plan = pipe.plan(small_env, "awaf", seed=1)
    assert plan.found
    pose, z = plan.poses[0], plan.z[0]
    for k, p in enumerate(plan.primitives):
        arc = pipe.awaf.batch(int(p), z[None, :])
        pose, z = advance(pose, arc)[0], arc.z_next[0]
        assert np.allclose(pose, plan.poses[k + 1], atol=1e-12)
        assert np.allclose(z, plan.z[k + 1], atol=1e-12)
    runs = np.split(plan.primitives, np.flatnonzero(np.diff(plan.primitives)) + 1)
    assert all(len(r) >= pipe.dwell for r in runs[:-1])


def test_awaf_plan_executes_almost_without_drift(pipe, small_env):
    plan = pipe.plan(small_env, "awaf", seed=1)
    red = pipe.execute(plan, small_env, "reduced")
    full = pipe.execute(plan, small_env, "full")
    assert not full.fell and full.strides == plan.strides
    assert red.final_drift_m < 1e-4
    assert full.final_drift_m < 1e-3
    # full and reduced agree up to the RK4 error of the reduced map (~1e-6 m per stride at 40 steps)
    assert np.max(np.linalg.norm(full.executed_xy - red.executed_xy, axis=1)) < 5e-5
    nwa = pipe.plan(small_env, "nwa", seed=1)
    assert pipe.execute(nwa, small_env, "reduced").final_drift_m > 10 * red.final_drift_m


def run(*args):
    return subprocess.run([sys.executable, "-m", "driftless.cli", *args], capture_output=True, text=True)


def test_cli_plan_and_execute_contracts(tmp_path, pipe):
    env = tmp_path / "small.toml"
    env.write_text(SMALL)
    out = tmp_path / "plan.json"
    cache = ["--cache", str(pipe.cache)]
    r = run("plan", "--env", str(env), "--actions", "awaf", "--seed", "1", "--out", str(out), "--json", *cache)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) == {"found", "strides", "iterations", "nodes", "wall_s", "actions"} and d["found"]
    r = run("execute", str(out), "--reduced", "--json", *cache)
    assert r.returncode == 0, r.stderr
    e = json.loads(r.stdout)
    assert set(e) == {"strides", "final_drift_m", "max_drift_m", "collision", "reached_goal", "fell"}
    assert e["strides"] == d["strides"] and not e["fell"]
    r = run("plan", "--env", str(env), "--max-iter", "2", "--out", str(tmp_path / "p2.json"), *cache)
    assert r.returncode == 1 and "closest distance" in r.stderr


@pytest.mark.parametrize("edit, word", [
    (("tolerance = 0.5", "tolerance = -1.0"), "tolerance"),
    (('type = "polygon"', 'type = "hexagon"'), "type"),
    (("x = 5.0", "x = 50.0"), "goal"),
    (("x = 0.0\ny = 0.0", "x = 2.3\ny = 0.0"), "start"),
    (("[goal]\nx = 5.0\ny = 1.5\ntolerance = 0.5\n", ""), "goal"),
])
def test_cli_bad_environment_exit_2(tmp_path, edit, word):
    env = tmp_path / "bad.toml"
    env.write_text(SMALL.replace(*edit, 1))
    r = run("plan", "--env", str(env), "--out", str(tmp_path / "p.json"))
    assert r.returncode == 2
    assert word in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args, word", [(("--sequences", "0"), "sequences"), (("--seed", "-1"), "seed"),
                                        (("--length", "0"), "length")])
def test_cli_drift_bad_arguments_exit_2(args, word):
    r = run("drift", *args)
    assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr


def test_cli_drift_json_contract(pipe):
    r = run("drift", "--sequences", "3", "--length", "6", "--seed", "2", "--json", "--cache", str(pipe.cache),
            "--quiet")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"nwa", "awaf", "sequences", "length", "seed"} <= set(d)
    assert set(d["nwa"]) == set(d["awaf"]) == {"mean_m", "std_m", "min_m", "max_m"}
    assert (d["sequences"], d["length"], d["seed"]) == (3, 6, 2)


def test_cli_execute_rejects_foreign_or_broken_plans(tmp_path, pipe):
    env = tmp_path / "small.toml"
    env.write_text(SMALL)
    out = tmp_path / "plan.json"
    assert run("plan", "--env", str(env), "--seed", "1", "--out", str(out), "--cache", str(pipe.cache)).returncode == 0
    doc = json.loads(out.read_text())
    doc["config"]["library"]["betas"] = [0.0, 0.1, -0.1]  # made with another library
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    r = run("execute", str(other), "--reduced")
    assert r.returncode == 2 and "another gait library" in r.stderr
    del doc["payload"]["environment"]
    other.write_text(json.dumps(doc))
    r = run("execute", str(other), "--reduced")
    assert r.returncode == 2 and "malformed plan" in r.stderr and "Traceback" not in r.stderr


def test_cli_unwritable_output_is_one_line(tmp_path):
    blocker = tmp_path / "file"  # a path under a file cannot be created
    blocker.write_text("x")
    r = run("urdf", "--out", str(blocker / "x.urdf"))
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
