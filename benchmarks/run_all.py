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
    ref = StrideMap(pipe.model, g, 640).rho(z)
    for n in (20, 40, 80):
        sm = StrideMap(pipe.model, g, n)
        out[f"reduced_stride_N{n}_us"] = 1e6 * timeit(lambda: sm.rho(z), 5, 200)
        out[f"reduced_stride_N{n}_error"] = float(np.max(np.abs(sm.rho(z) - ref)))
    sm = StrideMap(pipe.model, g, 40)
    out["reduced_stride_checked_N40_us"] = 1e6 * timeit(lambda: sm.evaluate(z), 5, 200)
    fo = FullOrderModel(pipe.model)
    st = fo.initial_state(g, z)
    out["full_order_stride_ms"] = 1e3 * timeit(lambda: fo.stride(g, st), 5, 1)
    fo8 = FullOrderModel(pipe.model, rtol=1e-8, atol=1e-9)
    fo10 = FullOrderModel(pipe.model, rtol=1e-10, atol=1e-11)
    out["full_order_stride_rtol1e-10_ms"] = 1e3 * timeit(lambda: fo10.stride(g, st), 5, 1)
    out["full_order_stride_rtol1e-8_ms"] = 1e3 * timeit(lambda: fo8.stride(g, st), 5, 1)
    out["full_order_step_ms"] = out["full_order_stride_ms"] / 2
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


BENCHES = {"model": bench_model, "strides": bench_strides, "arcs": bench_arcs, "plan": bench_plan}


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


if __name__ == "__main__":
    main(sys.argv[1:])
