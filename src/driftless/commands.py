"""The CLI's commands: each turns the parsed options into a RunConfig (overrides applied with
``RunConfig.replace``), calls the pipeline's stages, and prints a summary."""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from .artifacts import atomic_write_text, check_output_path, check_writable, save_artifact
from .cache import stage_key
from .config import RunConfig
from .errors import ConfigError, DriftlessError
from .experiments.push import push_study
from .experiments.report import REPORT_FILES
from .experiments.robustness import robustness_study
from .gaits import load_library
from .model.mjcf import floating_mjcf, pinned_mjcf
from .model.urdf import load_robot, urdf_string
from .pipeline import Pipeline
from .policy.navigator import root_plan
from .schema import SEED_MAX
from .planning import load_environment, load_plan, save_plan
from .sweep import Engine
from .viz.animate import animate, check_animation
from .viz.fig4 import plot_drift
from .viz.fig5 import plot_plan
from .viz.figure import FIGURE_SUFFIXES
from .viz.replay import write_replay
from .viz.walk import check_max_strides
from .walk import ENGINES


_INPUTS = {"config": "--config", "robot": "--robot", "library": "--library", "plan": "the plan",
           "env": "--env", "file": "the library"}
_OUTPUTS = {"out": "--out", "figure": "--figure", "replay": "--replay"}


def _same(a: Path, b: Path) -> bool:
    """Whether two paths are one file (symlinks and hard links followed)."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(args):
    """Refuse, before any work, an output path that is one of the command's inputs (or another
    output): writing it would replace the file the command reads. ``reproduce --out DIR`` writes
    ``REPORT_FILES`` in DIR; ``animate --out walk.gif`` writes walk.mp4 beside it too.

    Args:
        args: the parsed command line.
    Raises:
        ConfigError: naming both.
    """
    ins = [(what, Path(getattr(args, k))) for k, what in _INPUTS.items() if getattr(args, k, None)]
    outs = [(what, Path(getattr(args, k))) for k, what in _OUTPUTS.items() if getattr(args, k, None)]
    if args.command == "reproduce":
        outs = [(f"--out {outs[0][1]}", outs[0][1] / name) for name in REPORT_FILES] if outs else []
    elif args.command == "animate" and outs and outs[0][1].suffix.lower() == ".gif":
        outs.append(("--out (its MP4)", outs[0][1].with_suffix(".mp4")))
    if args.command in ("urdf", "mjcf"):
        ins = [(what, p) for what, p in ins if what == "--robot"]
    for i, (o_what, o) in enumerate(outs):
        for what, p in ins + outs[:i]:
            if _same(o, p):
                raise ConfigError(f"{o_what} {o}: is {what} {p}, which this command reads (or writes already); "
                                  "writing it would replace it: give another path", o_what, str(o))


def with_engine(cmd):
    """Run ``cmd(args)`` with the sweep engine of --workers / --scheduler open as ``args.sweep``
    (closed, and a local cluster stopped, when the command ends)."""
    @functools.wraps(cmd)
    def run(args) -> int:
        with Engine.open(args.workers, args.scheduler) as engine:
            args.sweep = engine
            return cmd(args)
    return run


def _pipe(args, **changes):
    """The pipeline of the common options (--config, --robot, --library, --cache, --quiet, and the
    sweep engine of ``with_engine``), with command-line overrides of config sections
    (``RunConfig.replace``; None leaves a value as it is)."""
    robot = args.robot
    cfg = RunConfig.load(args.config, robot)
    if args.library and robot is None:  # the library's own robot
        cfg = dataclasses.replace(cfg, robot=load_library(args.library).robot)
    return Pipeline(cfg.replace(**changes), args.library, args.cache, not args.quiet, robot_file=robot,
                    engine=getattr(args, "sweep", None))


def _emit(obj, as_json: bool, text: str):
    print(json.dumps(obj, indent=1) if as_json else text)


def cmd_urdf(args) -> int:
    params = load_robot(args.robot)
    out = check_output_path(args.out, (".urdf", ".xml"))
    atomic_write_text(out, urdf_string(params, 1 if args.side == "left" else -1))
    print(f"wrote {out}")
    return 0


def cmd_mjcf(args) -> int:
    params = load_robot(args.robot)
    out = check_output_path(args.out, (".xml", ".mjcf"))
    atomic_write_text(out, (pinned_mjcf if args.pinned else floating_mjcf)(params))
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
    lines.append(f"beta = {[round(b, 6) for b in lib.betas]}, hs_aux = {lib.base.hs_aux:.6g}, theta+ .. theta- "
                 "shared by all primitives")
    targets = lib.provenance.get("targets")
    if targets:
        lines.append("targets used: " + ", ".join(f"{k} = {[round(x, 4) for x in v] if isinstance(v, list) else round(v, 4)}"
                                                 for k, v in targets.items()))
    return "\n".join(lines)


@with_engine
def cmd_gaits(args) -> int:
    if args.action == "show":
        for opt, given in (("--out", args.out), ("--seed", args.seed is not None), ("--uncertified-ok", args.uncertified_ok)):
            if given:
                raise ConfigError(f"gaits show: {opt} is an option of optimising a library (driftless gaits --out FILE); "
                                  "gaits show only reads one (to keep its table, redirect gaits show --json)", opt)
        lib = load_library(args.file)
        _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib))
        return 0
    if not args.out:
        raise DriftlessError("gaits: give --out FILE to optimise a library, or 'gaits show [FILE]'")
    check_output_path(args.out, (".json",))
    pipe = _pipe(args, gaits={"seed": args.seed})
    lib = pipe.optimize_library()
    cert = Pipeline(pipe.cfg, lib, pipe.cache, pipe.progress, pipe.notice, engine=pipe.engine).certificate
    s = cert.summary()
    line = (f"certificate: N_d = {s['N_d']}, mu = {s['mu']:.4g}, epsilon = {s['epsilon']:.3f}, levels c_p = "
            f"{[round(c, 5) for c in s['levels_c']]}, Theorem 1 holds: {s['theorem1_holds']}")
    if not cert.theorem1_holds and not args.uncertified_ok:
        _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib) + "\n" + line)
        print(f"driftless gaits: {cert.premise_failure(list(lib.names))}; not written (give --uncertified-ok to "
              "write it anyway)", file=sys.stderr)
        return 3
    lib = dataclasses.replace(lib, provenance=lib.provenance | {"certificate": s})
    lib.save(args.out)
    pipe.store_library(lib)
    _emit([r.to_dict() for r in lib.reports], args.json, _gait_table(lib) + f"\n{line}\nwrote {args.out}")
    return 0


def _stage(args, stage: str):
    """The pipeline and one cached stage's result ("certificate" or "awaf"), written to --out too."""
    if args.out:
        check_output_path(args.out, (".json",))
    pipe = _pipe(args)
    result = pipe.certificate if stage == "certificate" else pipe.awaf
    if args.out:
        save_artifact(args.out, stage, result.to_dict(), stage_key(stage, pipe.cfg, pipe.library.config()))
    return pipe, result


def cmd_certify(args) -> int:
    pipe, cert = _stage(args, "certificate")
    s = cert.summary()
    _emit(s, args.json, "\n".join(f"{k:>18}: {v}" for k, v in s.items()))
    if not cert.theorem1_holds:
        print(f"driftless certify: {cert.premise_failure(list(pipe.library.names))}", file=sys.stderr)
        return 3
    return 0


def _warn_theorem1(pipe):
    """One line on stderr when the run's library does not satisfy Theorem 1's premise."""
    cert = pipe.certificate
    if not cert.theorem1_holds:
        print(f"driftless: warning: {cert.premise_failure(list(pipe.library.names))}", file=sys.stderr)


@with_engine
def cmd_fit(args) -> int:
    _, awaf = _stage(args, "awaf")
    errs = awaf.fit_errors()
    lines = [f"B_R: centre {tuple(round(c, 6) for c in awaf.box.center)}, R = {awaf.box.radius}"]
    for prim, fns in errs.items():
        lines.append(f"{prim}: " + ", ".join(f"{fn} held-out rms {e['heldout_rms']:.2e} max {e['heldout_max']:.2e}"
                                           for fn, e in fns.items()))
    _emit(errs, args.json, "\n".join(lines))
    return 0


@with_engine
def cmd_drift(args) -> int:
    if args.figure:
        check_output_path(args.figure, FIGURE_SUFFIXES)
    pipe = _pipe(args, drift={"sequences": args.sequences, "length": args.length, "seed": args.seed})
    _warn_theorem1(pipe)
    res = pipe.drift()
    d = res.to_dict()
    out = {"nwa": d["nwa"], "awaf": d["awaf"], "sequences": d["sequences"], "length": d["length"],
           "seed": d["seed"], "dwell": d["dwell"], "wall_s": pipe.timings.get("drift")}
    if args.figure:
        plot_drift(res, 0, args.figure)
    text = "\n".join([f"{'method':>6} {'mean [m]':>10} {'std [m]':>10} {'min [m]':>10} {'max [m]':>10}"] +
                     [f"{m.upper():>6} " + " ".join(f"{d[m][k]:10.4f}" for k in ("mean_m", "std_m", "min_m", "max_m"))
                      for m in ("nwa", "awaf")] +
                     [f"{d['sequences']} sequences x {d['length']} strides, seed {d['seed']}, dwell {d['dwell']}"])
    _emit(out, args.json, text)
    return 0


def _check_engine(command: str, engine: str):
    """--engine names a plant we have (``walk.ENGINES``).

    Raises:
        ConfigError: it does not.
    """
    if engine not in ENGINES:
        raise ConfigError(f"{command}: --engine must be one of {', '.join(ENGINES)}, got {engine!r}", "--engine",
                          engine)


def cmd_navigate(args) -> int:
    _check_engine("navigate", args.engine)
    if args.replay:
        check_output_path(args.replay, (".html",))
    if args.seed is not None and (isinstance(args.seed, bool) or not 0 <= args.seed <= SEED_MAX):
        raise ConfigError(f"navigate: --seed must be an integer in 0..{SEED_MAX}, got {args.seed}", "--seed", args.seed)
    env = load_environment(args.env, args.seed)
    pipe = _pipe(args)
    _warn_theorem1(pipe)
    t0 = time.perf_counter()
    ex = pipe.navigate(env, args.engine)
    wall = time.perf_counter() - t0
    if args.replay and ex.strides:
        write_replay(ex, root_plan(env, pipe.fixed_points[0]), env, pipe.library.names, args.replay)
    ms = 1e3 * np.asarray(ex.replan_s)
    s = {"reached": ex.reached_goal, "collision": ex.collision, "fell": ex.fell, "strides": ex.strides,
         "min_clearance_m": ex.min_clearance_m, "time_s": float(ex.path_t[-1]) if len(ex.path_t) else 0.0,
         "replans": ex.replan_count, "plan_ms": {"median": float(np.median(ms)) if len(ms) else None,
                                                 "max": float(np.max(ms)) if len(ms) else None},
         "engine": args.engine, "seed": args.seed, "movers": len(env.movers), "wall_s": wall}
    _emit(s, args.json, f"{'reached the goal' if ex.reached_goal else 'did not reach the goal'} in {s['strides']} strides "
          f"({s['time_s']:.1f} s of walking), collision {s['collision']}, fell {s['fell']}, least room "
          f"{s['min_clearance_m']:.3f} m; {s['replans']} plans, {s['plan_ms']['median'] or 0:.1f} ms median, "
          f"{s['plan_ms']['max'] or 0:.1f} ms max" + (f" ({ex.failure})" if ex.failure else ""))
    if ex.fell:
        print(f"driftless navigate: error: the robot fell after {ex.strides} strides: {ex.failure}", file=sys.stderr)
        return 2
    return 0


def cmd_plan(args) -> int:
    check_output_path(args.out, (".json",))
    env = load_environment(args.env)
    pipe = _pipe(args, planner={"seed": args.seed, "max_iter": args.max_iter, "goal_bias": args.goal_bias})
    _warn_theorem1(pipe)
    if env.movers:
        return _plan_horizon(args, pipe, env)
    plan = pipe.plan(env, args.actions)
    save_plan(args.out, plan, env, pipe.library.config())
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


def _plan_horizon(args, pipe, env) -> int:
    """``plan`` in a scene with movers: the receding-horizon planner's first H strides over AWAF."""
    if args.actions != "awaf":
        raise ConfigError(f"plan: a scene with moving obstacles is planned over awaf (the receding horizon); "
                          f"--actions {args.actions} plans static scenes only", "--actions", args.actions)
    plan, hp = pipe.first_horizon(env)
    save_plan(args.out, plan, env, pipe.library.config())
    out = {"found": plan.found, "strides": plan.strides, "iterations": plan.iterations, "nodes": plan.nodes,
           "wall_s": plan.wall_s, "actions": "awaf", "horizon": True, "free": hp.free,
           "clearance_m": hp.clearance if np.isfinite(hp.clearance) else None}
    if not hp.free:
        print(f"driftless plan: no free horizon of {pipe.cfg.horizon.strides} strides from the start (the "
              f"best keeps {hp.clearance:.3f} m from the movers); wrote it to {args.out}", file=sys.stderr)
        if args.json:
            print(json.dumps(out, indent=1))
        return 1
    _emit(out, args.json, f"first horizon ({len(env.movers)} moving obstacles): {plan.strides} strides, "
          f"{plan.nodes} sequences scored, {plan.wall_s * 1e3:.1f} ms, least room from movers "
          f"{hp.clearance:.3f} m{', reaches the goal' if plan.found else ''}; wrote {args.out} (walk the scene "
          f"with driftless navigate)")
    return 0


def _load_plan(args, pipe):
    lib = pipe.library
    plan, env = load_plan(args.plan, lib.config(), len(lib.names))
    if plan.horizon:
        raise DriftlessError(f"{args.plan}: the first horizon of a scene with moving obstacles, not a path to "
                             f"the goal; walk the scene with driftless navigate --env")
    return plan, env


def cmd_execute(args) -> int:
    _check_engine("execute", args.engine)
    if args.reduced and (args.engine == "mujoco" or args.replan or args.replay):
        other = "--engine mujoco" if args.engine == "mujoco" else "--replan" if args.replan else "--replay"
        raise ConfigError(f"execute: --reduced runs the reduced map only; it cannot be combined with {other}",
                          "--reduced", True)
    if args.out:
        check_output_path(args.out, (".json",))
    if args.figure:
        check_output_path(args.figure, FIGURE_SUFFIXES)
    if args.replay:
        check_output_path(args.replay, (".html",))
    pipe = _pipe(args)
    plan, env = _load_plan(args, pipe)
    if not plan.found:
        raise DriftlessError(f"{args.plan}: the plan did not reach the goal; nothing to execute")
    mode = "mujoco" if args.engine == "mujoco" else "reduced" if args.reduced else "full"
    ex = pipe.execute(plan, env, mode, replan=args.replan)
    if args.out:
        save_artifact(args.out, "execution", ex.to_dict(), {"plan": Path(args.plan).name})
    if args.figure:
        plot_plan(env, plan, ex.path_xy, replans=list(ex.replans) if args.replan else None).save(args.figure)
    if args.replay and ex.strides:
        page = write_replay(ex, plan, env, pipe.library.names, args.replay)
        print(f"wrote {page.path} ({page.strides} strides, {page.bytes / 1e6:.1f} MB)", file=sys.stderr)
    s = ex.summary() | ({"engine": "mujoco"} if args.engine == "mujoco" else {}) | (
        {"replans": ex.replan_count} if args.replan else {})
    _emit(s, args.json, f"{ex.mode} dynamics: {s['strides']} strides, final drift {s['final_drift_m'] * 1e3:.3f} mm, "
          f"max drift {s['max_drift_m'] * 1e3:.3f} mm, collision {s['collision']}, reached goal "
          f"{s['reached_goal']}, fell {s['fell']}" + (f" ({ex.failure})" if ex.failure else ""))
    if ex.fell:
        print(f"driftless execute: error: the robot fell after {ex.strides} of {plan.strides} strides: "
              f"{ex.failure}", file=sys.stderr)
        return 2
    return 0


def cmd_animate(args) -> int:
    out = check_output_path(args.out, (".gif", ".mp4", ".html"))
    if out.suffix.lower() != ".html":
        check_animation(out, args.fps, args.max_frames)
    check_max_strides(args.max_strides)
    pipe = _pipe(args)
    plan, env = _load_plan(args, pipe)
    lib = pipe.library
    walked = plan if args.max_strides is None else dataclasses.replace(
        plan, primitives=plan.primitives[:args.max_strides], poses=plan.poses[:args.max_strides + 1],
        z=plan.z[:args.max_strides + 1])
    ex = pipe.execute(walked, env, "full")
    if out.suffix.lower() == ".html":
        page = write_replay(ex, plan, env, lib.names, out)
        print(f"wrote {page.path} ({page.strides} strides, {page.duration_s:.1f} s of walking, "
              f"{page.bytes / 1e6:.1f} MB)")
        return 0
    a = animate(ex, plan, env, lib.names, args.out, args.fps, args.max_frames)
    wrote = " and ".join(str(x) for x in (a.gif, a.mp4) if x is not None)
    print(f"wrote {wrote} ({a.frames} frames, {a.strides} strides)")
    return 0


@with_engine
def cmd_push(args) -> int:
    _check_engine("push", args.engine)
    pipe = _pipe(args, push={"primitive": args.primitive, "impulse_ns": args.impulse_ns, "phases": args.phases,
                             "directions": args.directions, "strides": args.strides})
    lib, c = pipe.library, pipe.cfg.push
    if c.primitive not in lib.names:
        raise ConfigError(f"--primitive: expected one of {list(lib.names)}, got {c.primitive!r}", "primitive",
                          c.primitive)
    p = list(lib.names).index(c.primitive)
    res = push_study(pipe.walker_spec(args.engine, samples=0), lib.gaits[p], pipe.fixed_points[p], c, pipe.engine,
                     pipe.progress)
    s = res.summary()
    falls = [{"direction_deg": t.direction_deg, "phase": t.phase, "failure": t.failure} for t in res.trials if t.fell]
    worst = "none walked on" if s["worst_dz"] is None else f"worst |dz| after the pushed stride {s['worst_dz']:.3g} rad/s"
    rec = "" if s["recovered_strides"] is None else (f"; back within {c.recovered_tol:g} of z* after "
                                                     f"{s['recovered_strides']:.1f} strides on average "
                                                     f"({s['not_recovered']} not within the walk)")
    lines = [f"{c.primitive}, {c.impulse_ns:g} N s, {s['trials']} trials ({c.directions} directions x "
             f"{c.phases} phases): {s['falls']} falls; {worst}{rec}",
             f"  bound (the gait's zero dynamics over the stance toe): {s['above_bound']} pushes above theirs, "
             f"{s['falls_below_bound']} falls below theirs"]
    lines += [f"  fell: {f['direction_deg']:.0f} deg, phase {f['phase']:.3f}: {f['failure']}" for f in falls]
    _emit(s | {"falls_at": falls} | ({"engine": "mujoco"} if args.engine == "mujoco" else {}), args.json,
          "\n".join(lines))
    return 0


@with_engine
def cmd_robustness(args) -> int:
    _check_engine("robustness", args.engine)
    env = load_environment(args.env)
    pipe = _pipe(args, robustness={"trials": args.trials, "seed": args.seed, "mass_error": args.mass_error,
                                   "length_error": args.length_error, "push_ns": args.push_ns,
                                   "push_every": args.push_every, "policy": args.policy, "actions": args.actions})
    _warn_theorem1(pipe)
    study = pipe.cfg.robustness
    plan, supervision = pipe.robustness_run(env, study.policy, study.actions)
    res = robustness_study(pipe.walker_spec(args.engine), pipe.library.gaits, plan, env, study, supervision,
                           pipe.engine, pipe.progress)
    s = res.summary() | {"actions": study.actions} | ({"engine": "mujoco"} if args.engine == "mujoco" else {})
    e = s["final_error_m"]
    err = "all fell" if e["mean"] is None else f"final error mean {e['mean'] * 1e3:.3g} mm, max {e['max'] * 1e3:.3g} mm"
    walked = ("walks navigated from the start (horizon)" if study.policy == "horizon" else
              f"a {s['strides']}-stride {study.actions} plan ({study.policy})")
    movers = f" among {s['movers']} moving obstacles" if s["movers"] else ""
    _emit(s, args.json, f"{s['trials']} trials of {walked}{movers}: "
          f"reached {s['reached']} ({100 * s['reach_rate']:.0f} %), collisions {s['collisions']}, falls "
          f"{s['falls']}; {err}; {s['wall_s']:.1f} s")
    return 0


@with_engine
def cmd_reproduce(args) -> int:
    env = load_environment(args.env or _default_env())  # a bad file fails now, not after the stages
    moving = load_environment(args.moving_env or _default_env("crossing", "--moving-env"))
    if not moving.movers:
        raise ConfigError(f"reproduce: --moving-env {args.moving_env}: the scene '{moving.name}' has no moving "
                          "obstacles", "--moving-env", args.moving_env)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise DriftlessError(f"{args.out}: exists and is not a folder")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise DriftlessError(f"{args.out}: {existing} is a file, so the folder cannot be made")
    check_writable(existing, out)  # before the stages, not after them
    pipe = _pipe(args)
    _warn_theorem1(pipe)
    path = pipe.reproduce(args.out, env, log=(lambda *a: None) if args.quiet else print, moving_env=moving)
    print(f"report: {path} (and {Path(path).with_suffix('.html')})")
    return 0


def _default_env(name: str = "fig5", option: str = "--env") -> str:
    """environments/NAME.toml of the working folder or of the source tree (else: give ``option``)."""
    here = Path(__file__).resolve()
    for cand in (Path.cwd() / "environments" / f"{name}.toml", here.parents[2] / "environments" / f"{name}.toml"):
        if cand.is_file():
            return str(cand)
    raise DriftlessError(f"reproduce: environments/{name}.toml not found; give {option} FILE")
