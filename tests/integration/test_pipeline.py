"""The pipeline's wiring and its artifact cache: keys, invalidation, corrupt artifacts, reuse."""

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from driftless.config import RunConfig
from driftless.model.params import RobotParams
from driftless.pipeline import STAGE_SECTIONS, Pipeline, stage_key
from driftless.artifacts import content_hash

ROOT = Path(__file__).resolve().parents[2]


def _keys(cfg: RunConfig, library_config: dict) -> dict:
    return {s: content_hash(stage_key(s, cfg, library_config)) for s in STAGE_SECTIONS}


@pytest.mark.parametrize("changes, changed", [
    ({"fit": {"mesh_n": 12}}, {"awaf"}),
    ({"certificate": {"kappa": 0.0003}}, {"certificate", "awaf"}),
    ({"reduced": {"steps_per_step": 60}}, {"certificate", "awaf"}),
    ({"gaits": {"step_length_m": 0.36}}, {"gait_library"}),
    ({"drift": {"seed": 9}}, set()),
    ({"planner": {"max_iter": 10}}, set()),
    ({"execute": {"kp": 50.0}}, set()),
    ({"supervisor": {"replan_z": 0.1}}, set()),
    ({"mujoco": {"touchdown_n": 8.0}}, set()),
    ({"feedback": {"event_feedback": True}}, set()),
])
def test_a_changed_input_invalidates_exactly_the_stages_downstream(pipe, changes, changed):
    lib = pipe.library.config()
    before = _keys(pipe.cfg, lib)
    after = _keys(pipe.cfg.replace(**changes), lib)
    assert {s for s in STAGE_SECTIONS if before[s] != after[s]} == changed


def test_another_robot_changes_every_stage_key(pipe):
    """The library's config holds the robot, so the stages after the library move with it."""
    cfg = RunConfig(robot=RobotParams(torso_mass=13.0))
    lib = dict(pipe.library.config(), robot=cfg.robot.to_dict())
    before, after = _keys(pipe.cfg, pipe.library.config()), _keys(cfg, lib)
    assert all(before[s] != after[s] for s in STAGE_SECTIONS)


@pytest.mark.parametrize("damage", ["truncate", "edit"])
def test_a_corrupt_or_edited_artifact_is_recomputed_with_a_notice(pipe, tmp_path, damage):
    cert = pipe.certificate
    cache = tmp_path / "cache"
    shutil.copytree(pipe.cache, cache)
    path = cache / pipe.cache_path("certificate").name
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        doc = json.loads(path.read_text())
        doc["payload"]["N_d"] = 99
        path.write_text(json.dumps(doc))
    notices = []
    other = Pipeline(pipe.cfg, cache=cache, progress=False, notice=notices.append)
    again = other.certificate
    assert again.N_d == cert.N_d != 99
    assert len(notices) == 1 and "\n" not in notices[0] and path.name in notices[0]
    assert json.loads(path.read_text())["payload"]["N_d"] == cert.N_d  # rewritten, intact
    fresh = Pipeline(pipe.cfg, cache=cache, progress=False, notice=notices.append)
    assert fresh.certificate.N_d == cert.N_d and len(notices) == 1  # now a clean hit


def test_with_config_shares_what_does_not_depend_on_the_change(pipe):
    awaf, cert, maps = pipe.awaf, pipe.certificate, pipe.stride_maps
    other = pipe.with_config(fit={"mesh_n": 12})
    assert other.certificate is cert and other.stride_maps is maps and other.library is pipe.library
    assert "awaf" not in other.__dict__ and "awaf_build" not in other.__dict__
    same = pipe.with_config(drift={"seed": 4})
    assert same.awaf is awaf and same.cfg.drift.seed == 4
    new_cert = pipe.with_config(certificate={"kappa": 0.0003})
    assert "certificate" not in new_cert.__dict__ and new_cert.stride_maps is maps


def test_a_stage_is_recomputed_only_when_what_it_reads_changes(pipe, monkeypatch):
    """The sway margin walks the primitives' orbits: it reads the closed loop's gains, tolerances,
    friction and touchdown rule and the event law, not the supervisor, MuJoCo, the samples of a
    path or the report. Changing those simulates nothing again."""
    import driftless.pipeline as module
    sway = pipe.sway_margin
    calls = []
    monkeypatch.setattr(module, "sway_margin", lambda *a: calls.append(a) or 0.0)
    for change in ({"supervisor": {"replan_z": 0.1, "max_outside_box": 5, "recovery_primitive": "R2"}},
                   {"mujoco": {"touchdown_n": 9.0}}, {"execute": {"samples_per_phase": 3}},
                   {"report": {"trials": 0}}, {"robustness": {"trials": 3}}, {"push": {"impulse_ns": 2.0}}):
        assert pipe.with_config(**change).sway_margin == sway
    assert calls == []
    for change in ({"execute": {"kp": 50.0}}, {"execute": {"rtol": 1e-9}}, {"feedback": {"event_feedback": True}}):
        assert pipe.with_config(**change).sway_margin == 0.0
    assert len(calls) == 3


def test_cli_overrides_go_through_one_route(pipe):
    """--seed of plan becomes cfg.planner.seed via RunConfig.replace; None keeps the value."""
    cfg = pipe.cfg.replace(planner={"seed": 7, "max_iter": None})
    assert cfg.planner.seed == 7 and cfg.planner.max_iter == pipe.cfg.planner.max_iter
    from driftless.errors import ConfigError
    with pytest.raises(ConfigError, match=r"planner\.seed"):
        pipe.cfg.replace(planner={"seed": -1})


def test_readme_library_example_runs_as_written(pipe, monkeypatch, capsys):
    """The README's Library example, executed verbatim (on this session's artifact cache)."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Library\s+```python\n(.*?)```", text, re.S)
    assert block, "README has no Library example"
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr("driftless.pipeline.artifact_dir", lambda: pipe.cache)
    namespace = {}
    exec(compile(block.group(1), "README.md", "exec"), namespace)
    r, plan, ex = namespace["r"], namespace["plan"], namespace["ex"]
    assert np.allclose(r.z_next, namespace["lib"].reports[1].z_star, atol=1e-8)  # z*_2 is a fixed point
    assert plan.found and ex.final_drift_m < 1e-3 and not ex.fell
    assert capsys.readouterr().out.split() == [str(plan.strides), str(ex.final_drift_m)]


def test_keys_that_moved_out_of_execute_are_read_where_they_went(tmp_path):
    """A config of before the split ([execute] replan_z, event_feedback) still means what it meant,
    with one notice per key; the closed loop's keys stay in [execute]."""
    from driftless.config import RunConfig
    f = tmp_path / "old.toml"
    f.write_text("[execute]\nkp = 90.0\nreplan_z = 0.07\nevent_feedback = true\nfeedback_r = 0.5\n")
    notices = []
    cfg = RunConfig.load(f, notice=notices.append)
    assert cfg.execute.kp == 90.0 and cfg.supervisor.replan_z == 0.07
    assert cfg.feedback.event_feedback and cfg.feedback.feedback_r == 0.5
    assert len(notices) == 3 and all("\n" not in n and "is now [" in n for n in notices)
    assert RunConfig.load(None).supervisor == RunConfig().supervisor


def test_a_report_study_is_computed_once_per_input_and_a_damaged_file_recomputed(pipe, tmp_path):
    """The report's studies are cached by everything they read: the same inputs load the walk
    computed before (not recomputed), another input, config or source computes again, and a file
    whose bytes do not match its header is recomputed with a one-line notice."""
    from driftless.cache import ArtifactCache, source_hash, study_key
    from driftless.control.codegen import build_identity
    from driftless.planning.environment import load_environment
    env = load_environment(ROOT / "environments" / "fig5.toml")
    notices, calls = [], []
    store = ArtifactCache(tmp_path, notices.append)
    key = study_key("robustness", pipe.cfg, pipe.library, env)

    def compute():
        calls.append(1)
        return {"walk": np.arange(5.0), "n": len(calls)}
    first, _ = store.study("robustness", key, compute)
    again, _ = store.study("robustness", key, compute)
    assert calls == [1] and again["n"] == 1 and np.array_equal(again["walk"], first["walk"])
    # what it reads is in the key: the environment, any config section, the library, the code
    assert study_key("robustness", pipe.cfg, pipe.library, env.inflated_by(0.01, "a test")) != key
    assert study_key("robustness", pipe.cfg.replace(supervisor={"replan_z": 0.1}), pipe.library, env) != key
    assert study_key("moving", pipe.cfg, pipe.library, env) != key
    assert key["source"] == source_hash() and len(key["source"]) == 16
    assert key["build"] == build_identity() and key["build"]["casadi"]  # the C build decides the bits too
    (path,) = tmp_path.glob("robustness-*.pkl")
    raw = bytearray(path.read_bytes())
    raw[-3] ^= 0xFF
    path.write_bytes(bytes(raw))
    redone, _ = store.study("robustness", key, compute)
    assert calls == [1, 1] and redone["n"] == 2
    assert len(notices) == 1 and "\n" not in notices[0] and path.name in notices[0] and "recomputing" in notices[0]
    path.write_bytes(b"not a header\n")  # a truncated or foreign file: recomputed too
    assert store.study("robustness", key, compute)[0]["n"] == 3 and len(notices) == 2
    assert not [p for p in tmp_path.iterdir() if ".part" in p.name]


def test_only_the_newest_files_of_a_study_are_kept(pipe, tmp_path):
    """A code or config change leaves a study's old walks behind: the cache keeps the newest
    STUDY_FILES_KEPT of each study (and never the one just written), other studies untouched."""
    from driftless.cache import STUDY_FILES_KEPT, ArtifactCache, study_key
    store = ArtifactCache(tmp_path, lambda line: None)
    store.study("moving", study_key("moving", pipe.cfg, pipe.library), lambda: "other study")
    paths = []
    for seed in range(STUDY_FILES_KEPT + 2):
        key = study_key("robustness", pipe.cfg.replace(report={"seed": seed}), pipe.library)
        store.study("robustness", key, lambda: seed)
        paths.append(next(p for p in tmp_path.glob("robustness-*.pkl") if p not in paths))
        os.utime(paths[-1], ns=((seed + 1) * 10**9,) * 2)  # distinct ages (file clocks tick coarsely)
    left = set(tmp_path.glob("robustness-*.pkl"))
    assert left == set(paths[-STUDY_FILES_KEPT:]) and len(list(tmp_path.glob("moving-*.pkl"))) == 1
