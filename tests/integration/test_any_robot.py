"""A robot 10 % larger than the built-in one, end to end through the CLI: library by continuation,
Theorem 1, an AWAF plan on fig5 executed on the full model (slow: about 5 minutes)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_a_robot_ten_percent_larger_runs_end_to_end(tmp_path):
    robot = tmp_path / "big.toml"
    robot.write_text("femur_length = 0.44\ntibia_length = 0.44\ntorso_com_height = 0.264\nfemur_mass = 7.48\n"
                     "tibia_mass = 3.52\ntorso_mass = 13.2\nhip_width = 0.22\n")
    common = ["--robot", str(robot), "--cache", str(tmp_path / "cache"), "--quiet"]

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "driftless.cli", *args, *common], capture_output=True,
                              text=True, cwd=ROOT)
    r = cli("gaits", "--out", str(tmp_path / "lib.json"))
    assert r.returncode == 0, r.stderr
    assert "Theorem 1 holds: True" in r.stdout
    r = cli("certify", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["theorem1_holds"]
    r = cli("plan", "--env", "environments/fig5.toml", "--out", str(tmp_path / "plan.json"), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["found"], r.stderr
    r = cli("execute", str(tmp_path / "plan.json"), "--json")
    ex = json.loads(r.stdout)
    assert r.returncode == 0 and ex["reached_goal"] and not ex["collision"] and not ex["fell"]
    assert ex["final_drift_m"] <= 1e-3
