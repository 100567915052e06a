"""Speed benchmarks (not tests): run with `make bench` or `python benchmarks/run_all.py [names...]`.

Prints a table and writes benchmarks/results.json. Timings are medians of repeated runs.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from driftless.config import DriftConfig


def timeit(fn, repeat=5, number=1):
    fn()  # warm up (first-call loading, caches)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        ts.append((time.perf_counter() - t0) / number)
    return float(np.median(ts))


def bench_model():
    from driftless.model.impact import impact
    from driftless.model.robot import BipedModel
    m = BipedModel()
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-0.5, 0.5, 9), rng.normal(size=9)
    return {"mass_matrix_plus_nle_us": 1e6 * timeit(lambda: (m.mass_matrix(q), m.nonlinear_effects(q, qd)), 5, 2000),
            "impact_map_us": 1e6 * timeit(lambda: impact(m, q, qd), 5, 500)}


def _pipe():
    from driftless.config import RunConfig
    from driftless.pipeline import Pipeline
    return Pipeline(RunConfig.load(), progress=False)


def bench_strides():
    from driftless.control.full_order import FullOrderModel
    from driftless.control.stride_map import StrideMap
    pipe = _pipe()
    lib = pipe.library
    g, z = lib.gaits[1], np.array(lib.reports[1].z_star)
    out = {}
    ref = StrideMap(pipe.model, g, 640).rho(z)  # the reference: 640 RK4 steps per step
    for method, steps in (("rk4", (20, 40, 80)), ("rk8", (8, 12, 16))):
        for n in steps:
            sm = StrideMap(pipe.model, g, n, method=method)
            tag = f"reduced_stride_{method}_N{n}"
            out[f"{tag}_us"] = 1e6 * timeit(lambda: sm.rho(z), 7, 300)
            out[f"{tag}_error"] = float(np.max(np.abs(sm.rho(z) - ref)))
            out[f"{tag}_evaluations"] = sm.evaluations
            out[f"{tag}_ns_per_evaluation"] = 1e3 * out[f"{tag}_us"] / sm.evaluations
    sm = pipe.stride_maps[1]  # the default: [reduced] method and steps_per_step
    out["reduced_stride_checked_default_us"] = 1e6 * timeit(lambda: sm.evaluate(z), 5, 300)
    fo12 = FullOrderModel(pipe.model, rtol=1e-12, atol=1e-13)
    st = fo12.initial_state(g, z)
    z_ref = fo12.stride(g, st).z_next
    for rtol in (1e-8, 1e-9, 5e-10, 1e-10):  # 5e-10: the [execute] default
        fo = FullOrderModel(pipe.model, rtol=rtol, atol=rtol / 10)
        out[f"full_order_stride_rtol{rtol:.0e}_ms"] = 1e3 * timeit(lambda: fo.stride(g, st), 5, 1)
        out[f"full_order_stride_rtol{rtol:.0e}_error"] = float(np.max(np.abs(fo.stride(g, st).z_next - z_ref)))
    return out


def bench_arcs():
    pipe = _pipe()
    awaf = pipe.awaf
    z = pipe.fixed_points[0]
    Z = z + 0.02 * (np.random.default_rng(0).random((1_000_000, 2)) - 0.5)
    t_batch = timeit(lambda: awaf.batch(1, Z), 3, 1)
    nodes = np.random.default_rng(1).random((400, 2)) * 0.02 + z - 0.01
    out = {"awaf_single_action_us": 1e6 * timeit(lambda: awaf.action(1, z), 5, 20000),
           "awaf_batched_actions_per_s": 1e6 / t_batch,
           "waf_mesh_400_nodes_one_primitive_s": timeit(lambda: pipe.waf.batch(1, nodes), 3, 1)}
    t0 = time.perf_counter()
    res = pipe.drift(DriftConfig(50, 100, 0))
    out["drift_study_50x100_s"] = time.perf_counter() - t0
    d = res.to_dict()
    out["drift_awaf_mean_m"], out["drift_nwa_mean_m"] = d["awaf"]["mean_m"], d["nwa"]["mean_m"]
    return out


def bench_plan():
    from driftless.planning import load_environment
    pipe = _pipe()
    env = load_environment(Path(__file__).resolve().parents[1] / "environments" / "fig5.toml")
    out = {}
    for actions in ("awaf", "waf", "nwa"):
        walls, strides, found = [], [], 0
        for seed in range(10):
            pl = pipe.plan(env, actions, seed=seed)
            walls.append(pl.wall_s)
            strides.append(pl.strides)
            found += pl.found
        out[f"plan_{actions}_median_s"] = float(np.median(walls))
        out[f"plan_{actions}_max_s"] = float(np.max(walls))
        out[f"plan_{actions}_found_of_10"] = int(found)
        out[f"plan_{actions}_median_strides"] = float(np.median(strides))
    return out


def bench_page():
    """fig5's 3D replay page: its size, the time to write it, and the frame rate of its default
    view in headless Chromium (SwiftShader, the software renderer; 1280 x 720) while playing."""
    import shutil
    import tempfile
    from driftless.planning import load_environment
    from driftless.viz.replay import write_replay
    pipe = _pipe()
    env = load_environment(Path(__file__).resolve().parents[1] / "environments" / "fig5.toml")
    plan = pipe.plan(env, "awaf")
    lib = pipe.library
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        page = write_replay(pipe.model, lib.gaits, lib.names, pipe.cfg.execute, plan, env, Path(d) / "walk.html")
        out = {"page_write_s": time.perf_counter() - t0, "page_mb": page.bytes / 1e6, "page_strides": page.strides}
        chromium = shutil.which("chromium")
        if chromium is None:
            print("  (no chromium: frame rate not measured)")
            return out
        from playwright.sync_api import sync_playwright
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, args=[
                "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                "--disable-background-networking", "--disable-component-update", "--no-first-run"])
            tab = browser.new_page(viewport={"width": 1280, "height": 720})
            t0 = time.perf_counter()
            tab.goto(page.path.as_uri())
            tab.wait_for_function("window.driftlessReplay && window.driftlessReplay.frames > 2", timeout=60_000)
            out["page_first_frame_s"] = time.perf_counter() - t0
            fps = []
            for _ in range(3):
                r0, t0 = tab.evaluate("window.driftlessReplay.renders()"), time.perf_counter()
                tab.wait_for_timeout(3000)
                fps.append((tab.evaluate("window.driftlessReplay.renders()") - r0) / (time.perf_counter() - t0))
            out["page_fps_median"] = float(np.median(fps))
            browser.close()
    return out


def bench_mujoco():
    """The controller on MuJoCo's plant: R1 from z*_1 for 100 strides (wall time per stride, z after
    20 strides against z*_1, stride time), the first touchdown's measured qd 5 ms after it against the
    rigid impact map, and the fig5 AWAF plan executed open loop (drift, strides before a fall)."""
    from driftless.experiments.mujoco_execute import MujocoWalker
    from driftless.planning import load_environment
    pipe = _pipe()
    lib = pipe.library
    g, rep = lib.gaits[0], lib.reports[0]
    w = MujocoWalker(pipe.model, pipe.cfg.execute)
    state = w.initial_state(g, np.array(rep.z_star), (0.0, 0.0, 0.0))
    t0, z, dur, fell = time.perf_counter(), [], [], ""
    for _ in range(100):
        try:
            o = w.stride(g, state)
        except Exception as exc:  # a fall ends the walk; it is reported
            fell = str(exc)
            break
        state = o.state
        z.append(o.z_next)
        dur.append(o.duration)
    wall = time.perf_counter() - t0
    z = np.array(z)
    imp = np.array([np.max(np.abs(a - b)) for a, b in w.impacts])
    env = load_environment(Path(__file__).resolve().parents[1] / "environments" / "fig5.toml")
    ex = pipe.execute(pipe.plan(env, "awaf"), env, "mujoco")
    return {"mujoco_r1_strides_without_fall": len(z), "mujoco_r1_fall": fell or "none",
            "mujoco_stride_wall_s": wall / max(len(z), 1),
            "mujoco_r1_z20_q1dot": float(z[19, 0]), "mujoco_r1_z20_thetadot": float(z[19, 1]),
            "model_r1_zstar_q1dot": float(rep.z_star[0]), "model_r1_zstar_thetadot": float(rep.z_star[1]),
            "mujoco_r1_stride_time_s": float(np.mean(dur)), "model_r1_stride_time_s": float(rep.stride_time_s),
            "mujoco_post_impact_qd_error_median": float(np.median(imp)),
            "mujoco_fig5_open_loop_strides": ex.strides, "mujoco_fig5_open_loop_fell": ex.fell,
            "mujoco_fig5_open_loop_final_drift_m": ex.final_drift_m}


def bench_robustness():
    """The replanning supervisor on fig5 (issue 15's benchmarks): the wall time of one replan
    (repair, else a new RRT search over AWAF; median and max over the replans of 4 trials), how
    many were repairs, and a trial's wall time, on plants +-5 % mass / +-2 % length pushed with
    1 N s every 8 strides (the first seeds of the study)."""
    from driftless.experiments.robustness import pushed_walk
    from driftless.planning import load_environment
    pipe = _pipe()
    env = load_environment(Path(__file__).resolve().parents[1] / "environments" / "fig5.toml")
    plan, replan = pipe.robustness_run(env, "replan")
    times, walls, repaired, replans, reached = [], [], 0, 0, 0
    for trial in range(4):
        t0 = time.perf_counter()
        walk, _ = pushed_walk(pipe.cfg.robot, pipe.library.gaits, pipe.cfg.execute, plan, env, replan, 0, trial,
                              0.05, 0.02, 1.0, 8)
        walls.append(time.perf_counter() - t0)
        times += list(walk.replan_s)
        repaired += walk.repaired
        replans += walk.trial.replans
        reached += walk.trial.reached
    return {"replan_median_s": float(np.median(times)), "replan_max_s": float(np.max(times)),
            "replans": replans, "replans_repaired": repaired, "trial_wall_median_s": float(np.median(walls)),
            "trials_reached_of_4": reached}


def bench_push_trade():
    """Issue 18's trade, measured: what theta' margin a 3 N s push needs, and what it costs in
    turning and lateral CoP. From the shipped optimum, the gait optimisation continues with a
    larger ``min_thetadot`` (the least theta' along a step), for straight walking alone and for the
    turning pair alone (so that neither constrains the other); each optimum is pushed at 3 N s in
    8 directions x 8 phases. Also: a 3 N s backward push just after an impact with each output's
    interior Bezier coefficients shifted by +-0.1 or +-0.2 rad from the push on (what a step-level
    law could do), and a 2 N s one against the PD gains (it is the gait that decides)."""
    import dataclasses

    from driftless.control.event_feedback import shifted_alpha
    from driftless.control.full_order import Push
    from driftless.errors import DriftlessError, GaitFailure
    from driftless.experiments.push import push_study
    from driftless.gaits.library import build_library, load_library
    from driftless.gaits.optimize import GaitOptConfig, _turning_beta, optimize_parameters
    from driftless.model.robot import BipedModel
    pipe = _pipe()
    lib, model = load_library(), BipedModel()
    out = {}
    turning = (("R2", "R3"), (45.0, -45.0))
    for tag, names, turns, margin in (("straight", ("R1",), (0.0,), 0.45), ("turning", *turning, 0.42),
                                      ("turning", *turning, 0.48)):
        cfg = dataclasses.replace(GaitOptConfig(), names=names, turn_deg=turns, min_thetadot=margin, max_cop_m=0.2,
                                  cop_weight=5.0, turn_weight=30.0, rounds=(6,)).for_robot(model.params)
        key = f"{tag}_min_thetadot_{margin}"
        try:
            base, betas, zs, _ = optimize_parameters(model, lib.base, cfg, lib.fixed_points[0],
                                                     _turning_beta(lib.betas, 0.1), False)
        except DriftlessError as exc:
            out[key] = f"infeasible: {exc}"
            continue
        new = build_library(model, base, names, betas, zs[0], cfg.steps_per_step)
        rep = new.reports[0]
        res = push_study(model.params, new.gaits[0], pipe.cfg.execute, new.fixed_points[0], names[0], 3.0,
                         progress=False)
        out[key] = (f"turn {rep.dq1_deg:+.1f} deg, speed {rep.speed_mps:.3f} m/s, lateral CoP "
                    f"{rep.max_cop_offset_m:.3f} m, falls at 3 N s {res.summary()['falls']} of 64")
    shipped = push_study(model.params, lib.gaits[0], pipe.cfg.execute, lib.fixed_points[0], "R1", 3.0, progress=False)
    r2 = lib.reports[1]
    out["shipped_R1"] = (f"turn of R2 {r2.dq1_deg:+.1f} deg, lateral CoP {r2.max_cop_offset_m:.3f} m, "
                         f"R1 falls at 3 N s {shipped.summary()['falls']} of 64")
    fo, g, z = pipe.full_order(), lib.gaits[0], lib.fixed_points[0]
    rescued = 0
    for j in range(7):  # each output's interior coefficients shifted from the push (at the step's start) on
        for shift in (-0.2, -0.1, 0.1, 0.2):
            pushed = dataclasses.replace(g, alpha=shifted_alpha(g.alpha, np.eye(7)[j] * shift))
            state = fo.initial_state(g, z)
            try:
                for k in range(3):
                    push = Push(0, 0.0, (-3.0, 0.0)) if k == 0 else None
                    state = fo.stride(pushed if k == 0 else g, state, push).state
                rescued += 1
            except GaitFailure:
                pass
    out["bump_rescues_of_28"] = rescued
    for kp, kd in ((25.0, 10.0), (100.0, 20.0), (400.0, 40.0), (1600.0, 80.0)):
        fo = pipe.with_config(execute={"kp": kp, "kd": kd}).full_order()
        state = fo.initial_state(g, z)
        try:
            for k in range(3):
                state = fo.stride(g, state, Push(0, 0.0, (-2.0, 0.0)) if k == 0 else None).state
            out[f"backward_2ns_kp{kp:g}_kd{kd:g}"] = "walks on"
        except GaitFailure as exc:
            out[f"backward_2ns_kp{kp:g}_kd{kd:g}"] = f"falls: {str(exc)[:60]}"
    return out


def _localhost_cluster(n: int):
    """A scheduler and ``n`` single-threaded ``dask worker`` processes on localhost (the CLI a lab
    runs), as (address, processes)."""
    import socket
    import subprocess
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    time.sleep(3)
    procs.append(subprocess.Popen([dask, "worker", addr, "--nworkers", str(n), "--nthreads", "1", "--no-dashboard"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    return addr, procs


def bench_sweeps():
    """Each sweep on 1 worker (in-process), a LocalCluster of 2, and 2 ``dask worker`` processes
    on localhost, in one run; the clusters are warmed first (workers build their stride maps and
    closed loops); the fastest of 3 runs (2 for the drift study, 1 for the gait optimisation)."""
    from driftless.arcs.box import Box
    from driftless.arcs.mesh import Mesh, sample_mesh
    from driftless.config import RunConfig
    from driftless.experiments.push import push_study
    from driftless.gaits import optimize_library
    from driftless.model.robot import BipedModel
    from driftless.pipeline import Pipeline
    from driftless.sweep import Engine
    pipe = _pipe()
    names = tuple(pipe.library.names)
    box = Box(tuple(pipe.fixed_points.mean(axis=0)), 0.05)
    out, results = {}, {}

    def sweeps(engine, tag):
        p = Pipeline(RunConfig.load(), progress=False, engine=engine)
        p.waf  # noqa: B018
        sample_mesh(p.waf.batch, Mesh(box, 4), names, False, engine)  # warm the workers: stride maps,
        push_study(p.cfg.robot, p.library.gaits[0], p.cfg.execute, p.fixed_points[0], "R1", 0.0, 2, 2, 1, engine,
                   False)  # and the full-order closed loop

        def best(key, fn, repeat=3):  # the fastest of a few runs: the 2 cores are shared with other load
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                results[(tag, key)] = fn()
                times.append(time.perf_counter() - t0)
            return min(times)
        for n in (20, 40):
            out[f"mesh_{n}x{n}_{tag}_s"] = best(f"mesh{n}", lambda: sample_mesh(p.waf.batch, Mesh(box, n), names, False,
                                                                                engine))
        out[f"drift_200x100_{tag}_s"] = best("drift", lambda: p.drift(DriftConfig(200, 100, 0)).to_dict(), 2)
        out[f"push_R1_3Ns_64_trials_{tag}_s"] = best("push", lambda: push_study(
            p.cfg.robot, p.library.gaits[0], p.cfg.execute, p.fixed_points[0], "R1", 3.0, 8, 8, 10, engine,
            False).summary())
        t0 = time.perf_counter()
        results[(tag, "gaits")] = optimize_library(BipedModel(), RunConfig.load().gaits, False, engine).config()
        out[f"gaits_default_{tag}_s"] = time.perf_counter() - t0

    sweeps(Engine(), "serial")
    t0 = time.perf_counter()
    with Engine.open(workers=2) as e:
        out["local_cluster_2_start_s"] = time.perf_counter() - t0
        sweeps(e, "local2")
    addr, procs = _localhost_cluster(2)
    try:
        with Engine.open(scheduler=addr) as e:
            e.client.wait_for_workers(2, timeout=60)
            sweeps(e, "tcp2")
    finally:
        for pr in reversed(procs):
            pr.terminate()
            pr.wait()
    for key in ("mesh_20x20", "mesh_40x40", "drift_200x100", "push_R1_3Ns_64_trials", "gaits_default"):
        out[f"{key}_speedup_local2"] = out[f"{key}_serial_s"] / out[f"{key}_local2_s"]
        out[f"{key}_speedup_tcp2"] = out[f"{key}_serial_s"] / out[f"{key}_tcp2_s"]

    def same(a, b):
        if isinstance(a, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        if hasattr(a, "nodes"):
            return all(np.array_equal(x.z_next, y.z_next, equal_nan=True) and np.array_equal(x.ok, y.ok)
                       for x, y in zip(a.nodes + a.check, b.nodes + b.check))
        return a == b
    out["identical_results"] = all(same(results[("serial", k)], results[(t, k)]) for t in ("local2", "tcp2")
                                   for k in ("mesh20", "mesh40", "drift", "push", "gaits"))
    return out


BENCHES = {"model": bench_model, "strides": bench_strides, "arcs": bench_arcs, "plan": bench_plan,
           "page": bench_page, "mujoco": bench_mujoco, "sweeps": bench_sweeps, "robustness": bench_robustness,
           "push_trade": bench_push_trade}


def main(names):
    results = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "python": platform.python_version()}}
    for name in names or BENCHES:
        t0 = time.perf_counter()
        results[name] = BENCHES[name]()
        print(f"[{name}] ({time.perf_counter() - t0:.1f} s)")
        for k, v in results[name].items():
            print(f"  {k:40s} {v:.6g}" if isinstance(v, float) else f"  {k:40s} {v}")
    path = Path(__file__).with_name("results.json")
    old = json.loads(path.read_text()) if path.is_file() else {}
    old.update(results)
    path.write_text(json.dumps(old, indent=1) + "\n")


if __name__ == "__main__":  # the guard matters: Dask's workers start with spawn and import this file
    main(sys.argv[1:])
