"""The sweep engine: serial and Dask runs give the same bits, a dying worker neither corrupts the
cache nor hangs the sweep, a bad scheduler is one clear error."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pytest

from driftless.arcs.mesh import Mesh, evaluate_mesh
from driftless.arcs.box import Box
from driftless.arcs.synthetic import AnalyticArcs
from driftless.config import DriftConfig, RunConfig
from driftless.control.codegen import _intact, cache_dir
from driftless.control.stride_map import StrideMaps
from driftless.errors import ConfigError, DriftlessError
from driftless.pipeline import Pipeline
from driftless.sweep import Engine, check_engine_options

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers get this file's task functions by value

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cluster():
    with Engine.open(workers=2) as engine:
        yield engine


@pytest.fixture(scope="module")
def pipe():
    return Pipeline(RunConfig(), progress=False)


def _square(x):
    return x * x


def _add(a, b):
    return a + b


def test_serial_map_keeps_order_and_shared_arguments():
    e = Engine()
    assert not e.distributed
    assert e.map(_add, [(i,) for i in range(5)], shared=(10,), progress=False) == [10, 11, 12, 13, 14]


@pytest.mark.parametrize("workers,scheduler", [(0, None), (-1, None), (True, None), (1.5, None), (257, None),
                                               (1, ""), (1, "   "), (2, "tcp://127.0.0.1:8786")])
def test_bad_engine_options_are_config_errors(workers, scheduler):
    with pytest.raises(ConfigError):
        check_engine_options(workers, scheduler)


def test_a_cluster_silences_the_event_loops_own_traceback_and_restores_it():
    """An interrupt (Ctrl-C, SIGTERM) inside a call into the cluster makes distributed's event loop
    log a traceback of its cancelled callback on ``tornado.application`` (seen on a robustness
    run stopped by SIGTERM); the command reports the interrupt in one line, so that logger is
    silenced while a cluster is open, and only then."""
    import logging

    import distributed  # noqa: F401 (its import sets the logger's level once, for the process)
    log = logging.getLogger("tornado.application")
    before = log.level
    with Engine.open(workers=2):
        assert not log.isEnabledFor(logging.ERROR)
    assert log.level == before and log.isEnabledFor(logging.CRITICAL)
    with Engine.open(workers=1):  # in this process: nothing to silence
        assert log.level == before


def test_cluster_map_keeps_order(cluster):
    assert cluster.distributed
    assert cluster.map(_square, [(i,) for i in range(30)], progress=False) == [i * i for i in range(30)]


def test_stride_maps_pickle_without_compiled_functions(pipe):
    maps = pipe.waf.arc_map
    assert isinstance(maps, StrideMaps)
    back = pickle.loads(pickle.dumps(maps))
    assert back._maps is None and [g.to_dict() for g in back.gaits] == [g.to_dict() for g in maps.gaits]
    Z = pipe.fixed_points[:1] + 1e-3
    a, b = maps(0, Z), back(0, Z)
    assert np.array_equal(a.z_next, b.z_next) and np.array_equal(a.l, b.l)


def test_mesh_on_two_workers_is_bit_identical(cluster, pipe):
    box = Box(tuple(pipe.fixed_points.mean(axis=0)), 0.03)
    nodes = Mesh(box, 6).nodes
    serial = evaluate_mesh(pipe.waf.batch, 3, nodes, progress=False)
    dask = evaluate_mesh(pipe.waf.batch, 3, nodes, progress=False, engine=cluster)
    for a, b in zip(serial, dask):
        for f in ("z_next", "dq1", "l", "s", "ok"):
            assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=f != "ok")
    assert all(a.ok.all() for a in serial)


def test_drift_on_two_workers_is_bit_identical(cluster, pipe):
    d = DriftConfig(sequences=23, length=12, seed=5)
    serial = pipe.drift(d)
    dask = Pipeline(RunConfig(), progress=False, engine=cluster).drift(d)
    assert np.array_equal(serial.sequences, dask.sequences)
    for f in ("true_xy", "nwa_errors", "awaf_errors"):
        assert np.array_equal(getattr(serial, f), getattr(dask, f))
    assert serial.to_dict() == dask.to_dict()


def test_unpicklable_map_is_evaluated_here_with_a_warning(cluster):
    inner = AnalyticArcs()
    box = Box((2.2, 0.78), 0.05)
    with pytest.warns(UserWarning, match="cannot be pickled"):
        out = evaluate_mesh(lambda p, Z: inner(p, Z), 1, Mesh(box, 3).nodes, progress=False, engine=cluster)
    assert out[0].z_next.shape == (9, 2)


def test_task_errors_come_back_as_themselves(cluster):
    with pytest.raises(ConfigError, match="p: primitive index"):
        from driftless.arcs.actions import NWA
        nwa = NWA(("R1",), ((2.2, 0.78),), (0.0,), (0.68,), (0.0,))
        cluster.map(nwa.batch, [(5, np.zeros((1, 2)))], progress=False)


def _on_worker() -> bool:
    from distributed import get_worker
    try:
        get_worker()
    except ValueError:
        return False
    return True


class _DiesOnce:
    """An arc map whose first call on a worker kills that worker (a node lost mid-sweep)."""

    def __init__(self, inner, marker: str):
        self.inner, self.marker = inner, marker

    def __call__(self, p, Z):
        if _on_worker() and not os.path.exists(self.marker):
            Path(self.marker).write_text("died")
            os._exit(1)
        return self.inner(p, Z)


def _always_dies():
    os._exit(1)


def test_a_dying_worker_neither_corrupts_the_cache_nor_changes_the_result(cluster, pipe, tmp_path):
    box = Box(tuple(pipe.fixed_points.mean(axis=0)), 0.03)
    nodes = Mesh(box, 7).nodes
    serial = evaluate_mesh(pipe.waf.batch, 2, nodes, progress=False)
    dies = _DiesOnce(pipe.waf.arc_map, str(tmp_path / "died"))
    out = evaluate_mesh(dies, 2, nodes, progress=False, engine=cluster)
    assert (tmp_path / "died").exists()  # a worker did die
    for a, b in zip(serial, out):
        assert np.array_equal(a.z_next, b.z_next) and np.array_equal(a.ok, b.ok)
    libs = list(cache_dir().glob("*.so"))
    assert libs and all(_intact(lib) for lib in libs)


def test_a_task_that_kills_every_worker_fails_with_one_line(cluster):
    with pytest.raises(DriftlessError, match="worker died") as info:
        cluster.map(_always_dies, [()], progress=False)
    assert "\n" not in str(info.value)


def test_cli_scheduler_where_nothing_listens_exits_2_quickly(tmp_path):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "drift", "--quiet", "--scheduler", "tcp://127.0.0.1:9"],
                       capture_output=True, text=True, timeout=60)
    elapsed = time.perf_counter() - t0
    assert r.returncode == 2, r.stderr
    assert "no Dask scheduler answers" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    # our 5 s, not Dask's own 30 s connect timeout (the start-up and import beside another test worker
    # take a few seconds more)
    assert elapsed < 20.0


@pytest.mark.parametrize("argv", [["--workers", "0"], ["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
                                  ["--scheduler", ""]])
def test_cli_bad_engine_options_exit_2(argv):
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "drift", "--quiet", *argv], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_gait_optimisation_on_two_workers_is_bit_identical(cluster):
    """The finite-difference columns of the SLSQP gradients go to the workers; the path is the same."""
    from driftless.gaits import GaitOptConfig, initial_guess
    from driftless.gaits.optimize import optimize_parameters
    from driftless.model.robot import BipedModel
    model = BipedModel()
    template, z0, beta0 = initial_guess()
    cfg = GaitOptConfig(rounds=(1,), domain_margin=(0.03,), recentre_every=2, seed=3, init_jitter=1e-3)
    a = optimize_parameters(model, template, cfg, z0, beta0, progress=False, require_feasible=False)
    b = optimize_parameters(model, template, cfg, z0, beta0, progress=False, require_feasible=False, engine=cluster)
    assert np.array_equal(a[0].alpha, b[0].alpha) and a[1] == b[1] and a[2] == b[2] and a[3] == b[3]
    assert not np.array_equal(a[0].alpha[:, 1:], template.alpha[:, 1:])  # it did move


def test_push_study_on_two_workers_is_bit_identical(cluster, pipe):
    """Full-order trials (the kind of sweep the robustness study is made of) on the cluster."""
    from driftless.experiments.push import PushConfig, push_study
    args = (pipe.walker_spec(samples=0), pipe.library.gaits[1], pipe.fixed_points[1],
            PushConfig("R2", 1.5, phases=2, directions=3, strides=3))
    a = push_study(*args, progress=False)
    b = push_study(*args, engine=cluster, progress=False)
    assert a == b and a.summary() == b.summary()


def test_robustness_on_two_workers_is_bit_identical(cluster, pipe):
    """Perturbed, pushed plants, replanning: the same trials whichever engine runs them."""
    from driftless.experiments.robustness import RobustnessConfig, robustness_study
    from driftless.planning import load_environment
    env = load_environment(ROOT / "environments" / "fig5.toml")
    plan = pipe.plan(env, "awaf")
    study = RobustnessConfig(2, 7, mass_error=0.02, length_error=0.01, push_ns=1.0, push_every=12, policy="replan")
    args = (pipe.walker_spec(), pipe.library.gaits, plan, env, study, pipe.supervision(env))
    a = robustness_study(*args, progress=False)
    b = robustness_study(*args, engine=cluster, progress=False)
    assert a.trials == b.trials
    assert {k: v for k, v in a.summary().items() if k != "wall_s"} == {k: v for k, v in b.summary().items()
                                                                        if k != "wall_s"}


def test_mujoco_and_moving_scene_trials_on_two_workers_are_bit_identical(cluster, pipe):
    """MuJoCo's push trials (the C loop built on each worker) and trials of a moving scene (each
    drawing its movers on the worker) come back the same whichever engine runs them."""
    from driftless.experiments.push import PushConfig, push_study
    from driftless.experiments.robustness import RobustnessConfig, robustness_study
    from driftless.planning import load_environment
    args = (pipe.walker_spec("mujoco", samples=0), pipe.library.gaits[0], pipe.fixed_points[0],
            PushConfig("R1", 1.0, phases=1, directions=2, strides=2))
    a = push_study(*args, progress=False)
    b = push_study(*args, engine=cluster, progress=False)
    assert a == b and a.summary() == b.summary()
    env = load_environment(ROOT / "environments" / "crossing.toml")
    root, nav = pipe.robustness_run(env, "horizon")
    args = (pipe.walker_spec(), pipe.library.gaits, root, env, RobustnessConfig(2, 4, policy="horizon"), nav)
    a = robustness_study(*args, progress=False)
    b = robustness_study(*args, engine=cluster, progress=False)
    assert a.trials == b.trials and a.trials[0] != a.trials[1]
