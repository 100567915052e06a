"""Speed benchmarks (not tests): run with `make bench` or `python benchmarks/run_all.py [names...]`.

Prints a table and writes benchmarks/results.json. Timings are medians of repeated runs.
"""

from __future__ import annotations

import dataclasses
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
    from driftless.control.stride_map import StrideMap
    from driftless.walk import ExecConfig, WalkerSpec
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
    def walker(rtol):
        return WalkerSpec(pipe.cfg.robot, ExecConfig(rtol=rtol, atol=rtol / 10), samples=0).build()
    fo12 = walker(1e-12)
    st = fo12.reset(g, z)
    z_ref = fo12.stride_from(g, st).z_next
    for rtol in (1e-8, 1e-9, 5e-10, 1e-10):  # 5e-10: the [execute] default
        fo = walker(rtol)
        out[f"full_order_stride_rtol{rtol:.0e}_ms"] = 1e3 * timeit(lambda: fo.stride_from(g, st), 5, 1)
        out[f"full_order_stride_rtol{rtol:.0e}_error"] = float(np.max(np.abs(fo.stride_from(g, st).z_next - z_ref)))
    # the foot placement's prediction ([recovery] predict_rtol): the rest of a step from its impact on
    # the controller's model; a placement decision takes two or three of them
    from driftless.control.reaction import RecoveryConfig
    from driftless.model.impact import impact
    placing = WalkerSpec(pipe.cfg.robot, ExecConfig(), samples=0, recovery=RecoveryConfig(placement=True)).build()
    imp = impact(placing.plant, st.q, st.qd)
    step = placing.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    out["placement_predict_step_ms"] = 1e3 * timeit(lambda: placing.predict(step, imp.q, imp.qd), 5, 20)
    # the reaction's pick where no path stands (R1, 3 N s backward at the step's start): every h_c
    # length, then each with every landing shift, then the step's own law, each predicted for [recovery]
    # forecast_steps steps (all fall within this one here)
    from driftless.walk.model_walker import pelvis_velocity_jump, predictor
    from driftless.walk.outcome import Frame
    reacting = WalkerSpec(pipe.cfg.robot, ExecConfig(), samples=0).build()
    pred = predictor(reacting.law, reacting.friction, reacting.min_touchdown_progress, reacting.max_cop,
                     reacting.max_torque)

    def pushed_back(impulse_ns):  # the post-impact velocities after a backward push on the pelvis
        return imp.qd + pelvis_velocity_jump(reacting.plant, imp.q, np.array([-impulse_ns, 0.0, 0.0]),
                                             Frame(np.zeros(3), False))
    pushed = pushed_back(3.0)
    law = reacting.law.begin_step(g, g, imp.q, imp.qd, 1.0)
    asked = []

    def forecast(*a):
        asked.append(1)
        return pred.forecast(*a)
    out["reaction_pick_all_paths_ms"] = 1e3 * timeit(lambda: law.react(imp.q, imp.qd, pushed, forecast), 3, 1)
    out["reaction_pick_all_paths_predictions"] = len(asked) // 4  # timeit: one warm-up and 3 runs
    # the step back's plan from there ([recovery] step_back: one IPOPT solve; the push is above the bound)
    t0 = time.perf_counter()
    sb = reacting.step_back_plan((law, imp.q, imp.qd), imp.q, pushed)
    out["step_back_plan_s"] = time.perf_counter() - t0
    out["step_back_transition_s"] = float(sum(sb.durations))
    # a second one in the same process (4 N s): the problem is built, its states are parameters
    t0 = time.perf_counter()
    reacting.step_back_plan((law, imp.q, imp.qd), imp.q, pushed_back(4.0))
    out["step_back_plan_again_s"] = time.perf_counter() - t0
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
    ex = pipe.execute(plan, env, "full")
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        page = write_replay(ex, plan, env, pipe.library.names, Path(d) / "walk.html")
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
    from driftless.errors import GaitFailure
    from driftless.planning import load_environment
    pipe = _pipe()
    lib = pipe.library
    g, rep = lib.gaits[0], lib.reports[0]
    w = pipe.walker_spec("mujoco").build()
    w.reset(g, np.array(rep.z_star), (0.0, 0.0, 0.0))
    t0, z, dur, imp, fell = time.perf_counter(), [], [], [], ""
    for _ in range(100):
        try:
            o = w.stride(g)
        except GaitFailure as exc:  # a fall ends the walk; it is reported
            fell = str(exc)
            break
        z.append(o.z_next)
        dur.append(o.duration)
        imp.append(o.impact_error)
    wall = time.perf_counter() - t0
    z = np.array(z)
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
    from driftless.experiments.robustness import RobustnessConfig, trial_walk
    from driftless.planning import load_environment
    pipe = _pipe()
    env = load_environment(Path(__file__).resolve().parents[1] / "environments" / "fig5.toml")
    plan, sup = pipe.robustness_run(env, "replan")
    study = RobustnessConfig(4, 0, 0.05, 0.02, 1.0, 8, "replan")
    times, walls, repaired, replans, reached = [], [], 0, 0, 0
    for trial in range(4):
        t0 = time.perf_counter()
        walk = trial_walk(pipe.walker_spec(), pipe.library.gaits, plan, env, study, sup, trial)
        walls.append(time.perf_counter() - t0)
        times += list(walk.replan_s)
        repaired += walk.repaired
        replans += walk.replan_count
        reached += walk.reached_goal
    return {"replan_median_s": float(np.median(times)), "replan_max_s": float(np.max(times)),
            "replans": replans, "replans_repaired": repaired, "trial_wall_median_s": float(np.median(walls)),
            "trials_reached_of_4": reached}


def bench_peers():
    """One stride of R1 from its fixed point by each engine we have, side by side (issue 30): our
    compiled full-order model (DOP853 steps in C, rtol 5e-10), SciPy's DOP853 on Pinocchio's
    dynamics under the same controller (the reference implementation), MuJoCo's ``mj_step`` with
    our controller in its C loop (soft contact, 0.5 ms steps), and the reduced map rho_p (RK8, 12
    steps per step); each error is max |z_next - z_ref| against the compiled model at rtol 1e-12
    (MuJoCo's is a different plant: its error says how far its contact model walks from ours).
    Also a stride of a perturbed plant (+-5 % mass, +-2 % length) by the compiled closed loop of
    a plant that is not the model, against the Pinocchio reference on that plant."""
    from driftless.model.params import perturbed
    from driftless.walk import ExecConfig, WalkerSpec
    pipe = _pipe()
    lib = pipe.library
    g, z = lib.gaits[0], np.array(lib.reports[0].z_star)
    ref = WalkerSpec(pipe.cfg.robot, ExecConfig(rtol=1e-12, atol=1e-13), samples=0).build()
    st = ref.reset(g, z)
    z_ref = ref.stride_from(g, st).z_next
    out = {}
    engines = {"compiled": WalkerSpec(pipe.cfg.robot, pipe.cfg.execute, samples=0).build(),
               "pinocchio_scipy": WalkerSpec(pipe.cfg.robot, pipe.cfg.execute, samples=0, backend="pinocchio").build()}
    for name, w in engines.items():
        s0 = w.reset(g, z)
        out[f"{name}_stride_ms"] = 1e3 * timeit(lambda: w.stride_from(g, s0), 3 if name == "compiled" else 2, 1)
        out[f"{name}_error"] = float(np.max(np.abs(w.stride_from(g, s0).z_next - z_ref)))
    mj = pipe.walker_spec("mujoco", samples=0).build()
    def mj_stride():
        mj.reset(g, z, (0.0, 0.0, 0.0))
        return mj.stride(g)
    out["mujoco_stride_ms"] = 1e3 * timeit(mj_stride, 3, 1)
    out["mujoco_error"] = float(np.max(np.abs(mj_stride().z_next - z_ref)))
    sm = pipe.stride_maps[0]
    out["reduced_stride_ms"] = 1e3 * timeit(lambda: sm.rho(z), 5, 200)
    out["reduced_error"] = float(np.max(np.abs(sm.rho(z) - z_ref)))
    for name in ("pinocchio_scipy", "mujoco", "reduced"):
        out[f"{name}_over_compiled"] = out[f"{name}_stride_ms"] / out["compiled_stride_ms"]
    plant = perturbed(pipe.cfg.robot, 0.05, 0.02, np.random.default_rng(0))
    fast = pipe.walker_spec(samples=0).with_plant(plant).build()
    slow = dataclasses.replace(pipe.walker_spec(samples=0), backend="pinocchio").with_plant(plant).build()
    s0, s1 = fast.reset(g, z), slow.reset(g, z)
    out["perturbed_stride_ms"] = 1e3 * timeit(lambda: fast.stride_from(g, s0), 3, 1)
    out["perturbed_pinocchio_stride_ms"] = 1e3 * timeit(lambda: slow.stride_from(g, s1), 2, 1)
    out["perturbed_vs_pinocchio_error"] = float(np.max(np.abs(fast.stride_from(g, s0).z_next -
                                                              slow.stride_from(g, s1).z_next)))
    return out


def bench_navigate():
    """The receding-horizon navigator (issue 29): crossing and hall, seeds 0-9 on our model: one
    re-plan's wall time (median and max over every re-plan), reached / collisions / falls, and a
    walk's wall time."""
    from driftless.planning import load_environment
    pipe = _pipe()
    out = {}
    for name in ("crossing", "hall"):
        env = load_environment(Path(__file__).resolve().parents[1] / "environments" / f"{name}.toml")
        ms, walls, reached, hits, falls = [], [], 0, 0, 0
        for seed in range(10):
            t0 = time.perf_counter()
            ex = pipe.navigate(env.reseeded(seed))
            walls.append(time.perf_counter() - t0)
            ms += list(1e3 * np.asarray(ex.replan_s))
            reached += ex.reached_goal
            hits += ex.collision
            falls += ex.fell
        out |= {f"{name}_plan_ms_median": float(np.median(ms)), f"{name}_plan_ms_max": float(np.max(ms)),
                f"{name}_reached_of_10": reached, f"{name}_collisions": hits, f"{name}_falls": falls,
                f"{name}_walk_wall_median_s": float(np.median(walls))}
    return out


def bench_demo():
    """``driftless reproduce`` (what ``make demo`` runs) in a subprocess with a new, empty cache
    (cold: every compiled function, the certificate and the fits built) and again with it warm."""
    import subprocess
    import tempfile
    out = {}
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, DRIFTLESS_CACHE=str(Path(d) / "cache"))
        for run in ("cold", "warm"):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "driftless.cli", "reproduce", "--out", str(Path(d) / run),
                            "--quiet"], env=env, check=True, cwd=Path(__file__).resolve().parents[1])
            out[f"reproduce_{run}_s"] = time.perf_counter() - t0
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
    from driftless.experiments.push import PushConfig, push_study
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
        push_study(p.walker_spec(samples=0), p.library.gaits[0], p.fixed_points[0], PushConfig("R1", 0.0, 2, 2, 1),
                   engine, False)  # and the full-order closed loop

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
            p.walker_spec(samples=0), p.library.gaits[0], p.fixed_points[0], PushConfig("R1", 3.0), engine,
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
           "peers": bench_peers, "navigate": bench_navigate, "demo": bench_demo}


def _cpu() -> str:
    """The processor's model name (Linux), or the platform's."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(names):
    results = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "cpu": _cpu(),
                           "python": platform.python_version(), "date": time.strftime("%Y-%m-%d")}}
    for name in names or BENCHES:
        t0 = time.perf_counter()
        results[name] = BENCHES[name]() | {"date": time.strftime("%Y-%m-%d"), "cpu": results["machine"]["cpu"]}
        print(f"[{name}] ({time.perf_counter() - t0:.1f} s)")
        for k, v in results[name].items():
            print(f"  {k:40s} {v:.6g}" if isinstance(v, float) else f"  {k:40s} {v}")
    path = Path(__file__).with_name("results.json")
    old = json.loads(path.read_text()) if path.is_file() else {}
    old.update(results)
    path.write_text(json.dumps(old, indent=1) + "\n")


if __name__ == "__main__":  # the guard matters: Dask's workers start with spawn and import this file
    main(sys.argv[1:])
