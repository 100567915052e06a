"""`driftless reproduce` on a reduced configuration, and `driftless animate` (issues 7 and 17):
the report and the 3D replay page, opened in headless Chromium."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from tests.chromium import browser_page, image

from .test_plan_execute import SMALL, small_env  # noqa: F401  (small_env: a fixture)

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
[report]
trials = 1
push_ns = [0, 6]
mass_errors = [0, 0.1]
polar_directions = 2
polar_phases = 1
polar_strides = 1
polar_tol_ns = 2.0
moving_trials = 1
moving_speeds = [0.4]
moving_counts = [1]
"""
BACKGROUND = np.array([0xcf, 0xe3, 0xf5]) / 255.0  # the replay's sky


def run(*args):
    return subprocess.run([sys.executable, "-m", "driftless.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("repro")
    (d / "run.toml").write_text(REDUCED)
    (d / "small.toml").write_text(SMALL)
    return d


@pytest.fixture(scope="module")
def report(files):
    """The folder of a reduced ``reproduce`` in the small environment."""
    out = files / "out"
    r = run("reproduce", "--out", str(out), "--config", str(files / "run.toml"), "--env", str(files / "small.toml"),
            "--cache", str(files / "cache"), "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_a_second_reproduce_loads_the_studies_and_reports_the_same(files, report):
    """Warm caches: the same code and config load every study (robustness, pushes, MuJoCo, moving)
    instead of walking it again, and the report's results are the same."""
    studies = {p: p.stat().st_mtime_ns for p in (files / "cache").glob("*.pkl")}
    assert {p.name.split("-")[0] for p in studies} == {"robustness", "survivable_push", "mujoco", "moving"}
    out = files / "again"
    r = run("reproduce", "--out", str(out), "--config", str(files / "run.toml"), "--env", str(files / "small.toml"),
            "--cache", str(files / "cache"), "--quiet")
    assert r.returncode == 0 and "recomputing" not in r.stderr, r.stderr
    # loaded, not walked again: no study file written anew, none added
    assert {p: p.stat().st_mtime_ns for p in (files / "cache").glob("*.pkl")} == studies
    first, second = (report / "report.md").read_text(), (out / "report.md").read_text()
    for section in ("## Robustness", "## Push recovery", "## Execution in MuJoCo", "## Walking among moving"):
        assert first.split(section)[1].split("\n## ")[0] == second.split(section)[1].split("\n## ")[0], section


def test_reproduce_writes_every_section(report):
    out = report
    md = (out / "report.md").read_text()
    for section in ("## Model", "## Gait primitives", "## Certificate (Theorem 1)", "## AWAF fits (18)",
                    "## Table I", "## Planning and execution", "## Robustness", "## Push recovery",
                    "## Execution in MuJoCo", "## Walking among moving obstacles",
                    "## Wall time of each stage"):
        assert section in md
    assert "| AWAF plan replanned: strides, replans, reached goal, collision, fell |" in md
    for fig in ("fig3.png", "fig4.png", "fig5.png", "fig5_mujoco.png", "robustness.png", "fig5_pushed.png",
                "push_polar.png", "moving.png"):
        assert (out / fig).is_file() and fig in md
        with Image.open(out / fig) as im:
            assert im.format == "PNG" and im.size[0] > 100
    assert "0.6658" in md and "3.40 mm" in md  # the paper's values beside ours
    html = (out / "report.html").read_text()
    assert html.startswith("<!doctype html>") and "fig5.png" in html
    assert "robustness.png" in html and "walk.html" in html and (out / "walk.html").is_file()
    with Image.open(out / "robustness.png") as im:
        assert im.format == "PNG"
    # every reach rate in the robustness table is a percentage of the one trial
    robust = html.split(">Robustness: plants that are not the model, and pushes</h2>")[1].split("<h2")[0]
    rates = re.findall(r"<td>(\d+) %</td>", robust)
    assert len(rates) == 2 * (2 + 2) and set(rates) <= {"0", "100"}
    # the moving study: two policies, one speed and one count each, one trial a point
    moving = html.split(">Walking among moving obstacles</h2>")[1].split("<h2")[0]
    rates = re.findall(r"<td>(\d+) %</td>", moving)
    assert len(rates) == 2 * (1 + 1) and set(rates) <= {"0", "100"}
    # the push-recovery table: a row per primitive, impulses within the search's [0, 10] N s
    push = md.split("## Push recovery")[1].split("##")[0]
    rows = [ln for ln in push.splitlines() if re.match(r"\| R\d \|", ln)]
    assert len(rows) == 3
    for ln in rows:
        vals = [float(x) for x in ln.strip("|").split("|")[1:]]
        assert all(0 <= v <= 10 for v in vals) and vals[-1] == min(vals[:-1])


def test_report_opens_in_chromium(report, tmp_path):
    """report.html at a laptop's size: no JavaScript error, every figure loaded, no table wider
    than the page, and the embedded replay renders."""
    with browser_page(1366, 768) as (page, errors):
        page.goto((report / "report.html").as_uri())
        page.wait_for_load_state("load")
        widths = page.evaluate("() => ({page: document.documentElement.scrollWidth, "
                               "view: document.documentElement.clientWidth, "
                               "tables: [...document.querySelectorAll('table')].map("
                               "t => [t.scrollWidth, t.parentElement.clientWidth]), "
                               "images: [...document.images].map(i => i.complete && i.naturalWidth)})")
        assert widths["page"] <= widths["view"], "the page scrolls sideways"
        assert all(w <= c for w, c in widths["tables"]), f"a table overflows: {widths['tables']}"
        assert len(widths["images"]) >= 5 and all(w and w > 100 for w in widths["images"]), widths["images"]
        page.locator("iframe.replay").scroll_into_view_if_needed()
        replay = page.frame_locator("iframe.replay")
        frame = next(f for f in page.frames if f.url.endswith("walk.html"))
        frame.wait_for_function("window.driftlessReplay && window.driftlessReplay.frames > 5", timeout=30_000)
        assert replay.locator("canvas").count() == 1
        page.screenshot(path=str(tmp_path / "report.png"), full_page=True)
        assert errors == [], errors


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


@pytest.fixture(scope="module")
def walk(files):
    """A plan of the small environment and its 3D replay page."""
    plan = files / "plan.json"
    cache = ["--cache", str(files / "cache"), "--config", str(files / "run.toml")]
    if not plan.exists():
        r = run("plan", "--env", str(files / "small.toml"), "--seed", "1", "--out", str(plan), *cache)
        assert r.returncode == 0, r.stderr
    page = files / "walk.html"
    r = run("animate", str(plan), "--out", str(page), *cache)
    assert r.returncode == 0, r.stderr
    return page, json.loads(plan.read_text())["payload"]


def test_walk_html_is_self_contained(walk):
    page, plan = walk
    html = page.read_text()
    assert page.stat().st_size < 10e6
    assert not re.search(r"<script[^>]*\bsrc=", html) and not re.search(r"<link[^>]*\bhref=", html), \
        "the page loads a file"
    info = json.loads(re.search(r"var INFO = (.*);", html).group(1))
    assert len(info["strides"]) == info["planned"] == len(plan["primitives"])
    t = [s["t0"] for s in info["strides"]] + [info["strides"][-1]["t1"]]
    assert np.all(np.diff(t) > 0.5), "strides of a walk last about 2 s"


def _slider(page, fraction):
    """Click the Animations panel's time slider at ``fraction`` of its length."""
    box = page.locator("li.cr.number:has(span.property-name:text-is('time')) .slider").bounding_box()
    page.mouse.click(box["x"] + fraction * box["width"], box["y"] + box["height"] / 2)
    page.wait_for_timeout(300)


def test_walk_html_plays_and_scrubs_in_chromium(walk, tmp_path):
    """The page renders frames, the 3D canvas is not blank, no JavaScript error is logged, and the
    time slider moves the robot: screenshots at two times differ."""
    page_file, _ = walk
    with browser_page() as (page, errors):
        page.goto(page_file.as_uri())
        page.wait_for_function("window.driftlessReplay && window.driftlessReplay.frames > 5", timeout=30_000)
        r0 = page.evaluate("window.driftlessReplay.renders()")
        page.wait_for_timeout(1000)
        assert page.evaluate("window.driftlessReplay.renders()") > r0 + 5, "playing does not render frames"
        page.get_by_text("pause", exact=True).click()
        shots, pelvis, strides = [], [], []
        for k, fraction in enumerate((0.1, 0.8)):
            _slider(page, fraction)
            page.screenshot(path=str(tmp_path / f"walk{k}.png"))
            shots.append(image(tmp_path / f"walk{k}.png"))
            pelvis.append(np.array(page.evaluate("window.driftlessReplay.pelvis()")))
            strides.append(page.locator("#hud-stride").inner_text())
        assert errors == [], errors
    for shot in shots:
        drawn = np.any(np.abs(shot - BACKGROUND) > 0.05, axis=2)
        assert drawn.mean() > 0.2, "the 3D canvas is (almost) blank"
    assert np.linalg.norm(pelvis[1][:2] - pelvis[0][:2]) > 1.0, f"the slider did not move the robot: {pelvis}"
    assert 0.6 < pelvis[0][2] < 1.2, "the pelvis is not at walking height"
    assert strides[0] != strides[1]
    changed = np.any(np.abs(shots[1] - shots[0]) > 0.05, axis=2)
    assert changed.mean() > 0.01, "the two screenshots are the same"


def test_walk_frames_are_the_executed_walk(pipe, small_env):
    """The frames drawn are the recorded execution's (nothing is simulated again): the stance toe
    on the ground, rigid links, no jump at impacts, the stance side switching at each step, and
    the execution's drift."""
    from driftless.viz.walk import walk_frames
    env = small_env
    plan = pipe.plan(env, "awaf", seed=1)
    ex = pipe.execute(plan, env, "full")
    w = walk_frames(ex, max_strides=3)
    assert w.strides == 3 and not w.failure and np.all(np.diff(w.t) > 0)
    left, right = w.legs()
    stance = np.where(w.right_stance[:, None], right[:, 0], left[:, 0])
    swing = np.where(w.right_stance[:, None], left[:, 0], right[:, 0])
    assert np.max(np.abs(stance[:, 2])) < 1e-9 and np.min(swing[:, 2]) > -1e-9
    p = pipe.cfg.robot
    for leg in (left, right):
        assert np.allclose(np.linalg.norm(leg[:, 1] - leg[:, 0], axis=1), p.tibia_length, atol=1e-9)
        assert np.allclose(np.linalg.norm(leg[:, 2] - leg[:, 1], axis=1), p.femur_length, atol=1e-9)
    pts = np.concatenate([left, right, w.torso], axis=1)
    assert np.max(np.linalg.norm(np.diff(pts, axis=0), axis=2)) < 0.15, "a point jumps between samples"
    assert np.count_nonzero(np.diff(w.right_stance.astype(int))) == 2 * 3 - 1  # two steps a stride
    assert np.array_equal(w.drift_m, ex.drift_m[:3]) and np.array_equal(w.primitives, ex.primitives[:3])
    path = ex.path_xy[1:]  # the CoM the execution sampled: the frames draw those very samples
    assert all(np.any(np.all(path == c, axis=1)) for c in w.com[:, :2])


def test_reproduce_without_a_plan_skips_replay_and_curves(pipe, tmp_path):
    """No plan within the budget: the report still comes, saying why the replay and the
    robustness curves are missing, instead of failing after every stage."""
    from driftless.planning import Environment
    env = Environment(name="tiny_budget", bounds=(-2.0, 8.0, -4.0, 4.0), robot_radius=0.3, start=(0.0, 0.0),
                      heading_deg=0.0, goal=(6.0, 3.0), tolerance=0.3)
    p = pipe.with_config(planner=dict(max_iter=1), drift=dict(sequences=2, length=5),
                         report=dict(trials=1, push_ns=[0.0], mass_errors=[0.0], polar_directions=0))
    md = p.reproduce(tmp_path, env, log=lambda *a: None).read_text()
    assert "Robustness curves skipped: no awaf plan found in 'tiny_budget'" in md
    assert not (tmp_path / "walk.html").exists() and not (tmp_path / "robustness.png").exists()
    assert (tmp_path / "report.html").is_file()


def test_mjcf_and_execute_in_mujoco(walk, files, tmp_path):
    """``mjcf`` writes a model MuJoCo loads; ``execute --engine mujoco --json`` runs the plan on it
    and prints execute's keys plus the engine."""
    import mujoco
    r = run("mjcf", "--out", str(tmp_path / "robot.xml"))
    assert r.returncode == 0, r.stderr
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "robot.xml"))
    assert m.nu == 12
    r = run("execute", str(files / "plan.json"), "--engine", "mujoco", "--json", "--cache", str(files / "cache"),
            "--config", str(files / "run.toml"), "--quiet")
    out = json.loads(r.stdout)
    assert out["engine"] == "mujoco"
    assert set(out) >= {"strides", "final_drift_m", "max_drift_m", "collision", "reached_goal", "fell"}
    assert r.returncode == (2 if out["fell"] else 0), r.stderr
    assert out["strides"] >= 3, "the robot fell within three strides in MuJoCo"


def test_a_replanned_mujoco_walk_can_be_watched(walk, files, tmp_path):
    """``execute --engine mujoco --replan --replay walk.html`` writes the page of the walk that was
    run (MuJoCo's own samples, its replans and pushes counted): it renders in Chromium, the HUD
    names MuJoCo, and the slider moves the robot along the walk."""
    page_file = tmp_path / "walk.html"
    r = run("execute", str(files / "plan.json"), "--engine", "mujoco", "--replan", "--replay", str(page_file),
            "--json", "--cache", str(files / "cache"), "--config", str(files / "run.toml"), "--quiet")
    out = json.loads(r.stdout)
    assert r.returncode == (2 if out["fell"] else 0), r.stderr
    assert out["engine"] == "mujoco" and "replans" in out and page_file.is_file()
    with browser_page() as (page, errors):
        page.goto(page_file.as_uri())
        page.wait_for_function("window.driftlessReplay && window.driftlessReplay.frames > 5", timeout=30_000)
        info = page.evaluate("window.driftlessReplay.info")
        assert info["engine"] == "MuJoCo's plant" and len(info["strides"]) == out["strides"]
        assert info["replans"] <= out["replans"]
        page.get_by_text("pause", exact=True).click()
        pelvis = []
        for k, fraction in enumerate((0.1, 0.8)):
            _slider(page, fraction)
            pelvis.append(np.array(page.evaluate("window.driftlessReplay.pelvis()")))
        page.screenshot(path=str(tmp_path / "mujoco.png"))
        assert "MuJoCo" in page.locator("#hud-summary").inner_text()
        assert errors == [], errors
    drawn = np.any(np.abs(image(tmp_path / "mujoco.png") - BACKGROUND) > 0.05, axis=2)
    assert drawn.mean() > 0.2, "the 3D canvas is (almost) blank"
    assert np.linalg.norm(pelvis[1][:2] - pelvis[0][:2]) > 1.0 and 0.6 < pelvis[0][2] < 1.2, pelvis


def test_execute_with_replanning_on_the_model(walk, files, tmp_path):
    """``execute --replan`` on our full-order model: the robot is the model, so the supervisor
    never needs to replan and the walk is ``execute --full``'s."""
    common = ["--cache", str(files / "cache"), "--config", str(files / "run.toml"), "--quiet", "--json"]
    full = json.loads(run("execute", str(files / "plan.json"), *common).stdout)
    r = run("execute", str(files / "plan.json"), "--replan", "--figure", str(tmp_path / "f.png"), *common)
    assert r.returncode == 0, r.stderr
    sup = json.loads(r.stdout)
    assert sup["replans"] == 0 and sup["reached_goal"] and not sup["fell"] and not sup["collision"]
    assert sup["strides"] == full["strides"]
    assert np.isclose(sup["final_drift_m"], full["final_drift_m"], rtol=0, atol=1e-9)
    assert (tmp_path / "f.png").is_file()
