"""The CLI's commands: each parses nothing, calls the library (``pipeline``), prints a summary."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .errors import DriftlessError


def _pipe(args):
    from .pipeline import Pipeline
    return Pipeline.from_args(args)


def _emit(obj, as_json: bool, text: str):
    print(json.dumps(obj, indent=1) if as_json else text)


def cmd_urdf(args) -> int:
    from .config import load_robot
    from .model.urdf import urdf_string
    params = load_robot(args.robot)
    out = Path(args.out)
    from .artifacts import atomic_write_text
    atomic_write_text(out, urdf_string(params, 1 if args.side == "left" else -1))
    print(f"wrote {out}")
    return 0


def _gait_table(lib) -> str:
    cols = [("name", "{}"), ("dq1_deg", "{:+.2f}"), ("step_length_m", "{:.3f}"), ("speed_mps", "{:.3f}"),
            ("stride_time_s", "{:.3f}"), ("spectral_radius", "{:.4f}"), ("min_normal_force_n", "{:.1f}"),
            ("max_friction_ratio", "{:.3f}"), ("max_cop_offset_m", "{:.3f}")]
    head = " ".join(f"{c:>18}" for c, _ in cols) + f" {'z_star':>24} {'peak torque (N m)':>20}"
    lines = [head]
    for r in lib.reports:
        d = r.to_dict()
        row = " ".join(f"{f.format(d[c]):>18}" for c, f in cols)
        row += f" {'(%.6f, %.6f)' % tuple(d['z_star']):>24} {max(d['peak_torque_nm']):>20.1f}"
        lines.append(row)
    lines.append(f"beta = {[round(b, 6) for b in lib.betas]}, theta+ .. theta- shared by all primitives")
    return "\n".join(lines)


def cmd_gaits(args) -> int:
    from .gaits import load_library
    if args.action == "show":
        lib = load_library(args.file)
        _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib))
        return 0
    if not args.out:
        raise DriftlessError("gaits: give --out FILE to optimise a library, or 'gaits show [FILE]'")
    pipe = _pipe(args)
    lib = pipe.optimise_library(seed=args.seed)
    lib.save(args.out)
    _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib) + f"\nwrote {args.out}")
    return 0


def cmd_certify(args) -> int:
    pipe = _pipe(args)
    cert = pipe.certificate
    d = cert.to_dict()
    if args.out:
        from .artifacts import save_artifact
        save_artifact(args.out, "certificate", d, pipe._key("certificate"))
    s = cert.summary()
    _emit(s, args.json, "\n".join(f"{k:>18}: {v}" for k, v in s.items()))
    return 0


def cmd_fit(args) -> int:
    pipe = _pipe(args)
    awaf = pipe.awaf
    if args.out:
        from .artifacts import save_artifact
        save_artifact(args.out, "awaf", awaf.to_dict(), pipe._key("certificate", "fit"))
    errs = awaf.fit_errors()
    lines = [f"B_R: centre {tuple(round(c, 6) for c in awaf.box.center)}, R = {awaf.box.radius}"]
    for prim, fns in errs.items():
        lines.append(f"{prim}: " + ", ".join(f"{fn} held-out rms {e['heldout_rms']:.2e} max {e['heldout_max']:.2e}"
                                           for fn, e in fns.items()))
    _emit(errs, args.json, "\n".join(lines))
    return 0


def cmd_drift(args) -> int:
    pipe = _pipe(args)
    res = pipe.drift(args.sequences, args.length, args.seed)
    d = res.to_dict()
    out = {"nwa": d["nwa"], "awaf": d["awaf"], "sequences": d["sequences"], "length": d["length"],
           "seed": d["seed"], "dwell": d["dwell"], "wall_s": pipe.timings.get("drift")}
    if args.figure:
        from .experiments.figures import plot_drift
        plot_drift(res, 0, args.figure)
    text = "\n".join([f"{'method':>6} {'mean [m]':>10} {'std [m]':>10} {'min [m]':>10} {'max [m]':>10}"] +
                     [f"{m.upper():>6} " + " ".join(f"{d[m][k]:10.4f}" for k in ("mean_m", "std_m", "min_m", "max_m"))
                      for m in ("nwa", "awaf")] +
                     [f"{d['sequences']} sequences x {d['length']} strides, seed {d['seed']}, dwell {d['dwell']}"])
    _emit(out, args.json, text)
    return 0


def cmd_plan(args) -> int:
    from .artifacts import save_artifact
    from .planning import load_environment
    env = load_environment(args.env)
    pipe = _pipe(args)
    plan = pipe.plan(env, args.actions, args.seed, args.max_iter, args.goal_bias)
    save_artifact(args.out, "plan", plan.to_dict() | {"env_file": str(Path(args.env).resolve()),
                                                    "environment": env.to_dict()},
                  {"library": pipe.library.config(), "actions": args.actions})
    out = {"found": plan.found, "strides": plan.strides, "iterations": plan.iterations, "nodes": plan.nodes,
           "wall_s": plan.wall_s, "actions": args.actions}
    if not plan.found:
        print(f"driftless plan: no plan within {plan.iterations} iterations; closest distance to the goal "
              f"{plan.closest:.3f} m (tolerance {env.tolerance} m)", file=sys.stderr)
        if args.json:
            print(json.dumps(out | {"closest_m": plan.closest}, indent=1))
        return 1
    _emit(out, args.json, f"plan found: {plan.strides} strides, {plan.iterations} iterations, {plan.nodes} "
          f"nodes, {plan.wall_s:.3f} s ({args.actions}); wrote {args.out}")
    return 0


def load_plan(path, pipe=None):
    """A plan artifact and its environment; with ``pipe``, check it was made with pipe's gaits."""
    from .artifacts import load_artifact
    from .errors import ConfigError
    from .planning import Environment, Plan
    art = load_artifact(path, "plan")
    doc = art["payload"]
    try:
        env = Environment.from_dict(doc["environment"])
        plan = Plan.from_dict({k: v for k, v in doc.items() if k not in ("env_file", "environment")})
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{path}: malformed plan artifact ({exc!r})", str(path)) from None
    if pipe is not None and art["config"].get("library") != pipe.library.config():
        raise ConfigError(f"{path}: the plan was made with another gait library or robot than this run's "
                          "(give the same --library/--robot/--config as for 'plan')", "library")
    return plan, env


def cmd_execute(args) -> int:
    pipe = _pipe(args)
    plan, env = load_plan(args.plan, pipe)
    if not plan.found:
        raise DriftlessError(f"{args.plan}: the plan did not reach the goal; nothing to execute")
    ex = pipe.execute(plan, env, "reduced" if args.reduced else "full")
    if args.out:
        from .artifacts import save_artifact
        save_artifact(args.out, "execution", ex.to_dict(), {"plan": str(args.plan)})
    if args.figure:
        from .planning.plot import plot_plan
        plot_plan(env, plan, ex.path_xy).save(args.figure)
    s = ex.summary()
    _emit(s, args.json, f"{ex.mode} dynamics: {s['strides']} strides, final drift {s['final_drift_m'] * 1e3:.3f} mm, "
          f"max drift {s['max_drift_m'] * 1e3:.3f} mm, collision {s['collision']}, reached goal "
          f"{s['reached_goal']}, fell {s['fell']}" + (f" ({ex.failure})" if ex.failure else ""))
    return 0


def cmd_animate(args) -> int:
    from .viz.animate import animate
    pipe = _pipe(args)
    plan, env = load_plan(args.plan, pipe)
    a = animate(pipe, plan, env, args.out, args.fps, args.max_frames, args.max_strides)
    print(f"wrote {a.gif} ({a.frames} frames, {a.strides} strides)" + (f" and {a.mp4}" if a.mp4 else ""))
    return 0


def cmd_reproduce(args) -> int:
    from .experiments.report import reproduce
    env = args.env or _default_env()
    pipe = _pipe(args)
    path = reproduce(pipe, args.out, env, log=(lambda *a: None) if args.quiet else print)
    print(f"report: {path} (and {Path(path).with_suffix('.html')})")
    return 0


def _default_env() -> str:
    """environments/fig5.toml of the working folder or of the source tree."""
    here = Path(__file__).resolve()
    for cand in (Path.cwd() / "environments" / "fig5.toml", here.parents[2] / "environments" / "fig5.toml"):
        if cand.is_file():
            return str(cand)
    raise DriftlessError("reproduce: environments/fig5.toml not found; give --env FILE")
