"""`driftless reproduce` on a reduced configuration, and `driftless animate` (issue 7)."""

import subprocess
import sys

import pytest
from PIL import Image

from .test_plan_execute import SMALL

REDUCED = """
[certificate]
n_fit_samples = 300
n_check_samples = 400
n_set_samples = 2000
bisection_iters = 6
[fit]
mesh_n = 12
degrees = [4, 6, 5, 6]
[drift]
sequences = 4
length = 12
"""


def run(*args):
    return subprocess.run([sys.executable, "-m", "driftless.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("repro")
    (d / "run.toml").write_text(REDUCED)
    (d / "small.toml").write_text(SMALL)
    return d


def test_reproduce_writes_every_section(files):
    out = files / "out"
    r = run("reproduce", "--out", str(out), "--config", str(files / "run.toml"), "--env", str(files / "small.toml"),
            "--cache", str(files / "cache"), "--quiet")
    assert r.returncode == 0, r.stderr
    md = (out / "report.md").read_text()
    for section in ("## Model", "## Gait primitives", "## Certificate (Theorem 1)", "## AWAF fits (18)",
                    "## Table I", "## Planning and execution", "## Wall time of each stage"):
        assert section in md
    for fig in ("fig3.png", "fig4.png", "fig5.png"):
        assert (out / fig).is_file() and fig in md
        with Image.open(out / fig) as im:
            assert im.format == "PNG" and im.size[0] > 100
    assert "0.6658" in md and "3.40 mm" in md  # the paper's values beside ours
    html = (out / "report.html").read_text()
    assert html.startswith("<!doctype html>") and "fig5.png" in html


def test_animate_writes_gif_with_expected_frames(files):
    plan = files / "plan.json"
    cache = ["--cache", str(files / "cache"), "--config", str(files / "run.toml")]
    r = run("plan", "--env", str(files / "small.toml"), "--seed", "1", "--out", str(plan), *cache)
    assert r.returncode == 0, r.stderr
    gif = files / "walk.gif"
    r = run("animate", str(plan), "--out", str(gif), "--max-frames", "12", "--max-strides", "1", *cache)
    assert r.returncode == 0, r.stderr
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 12
