"""The stages wired together, with the artifact cache (docs/architecture.md §1):

RobotParams -> BipedModel -> GaitLibrary -> Certificate -> AWAF -> drift study / plans -> execution.

``Pipeline`` holds a ``RunConfig`` and computes each stage on first use by calling the stage's own
function with exactly what it needs; it computes nothing itself. The expensive artifacts (a gait
library for a non-shipped robot or configuration, the certificate, the AWAF fits) are cached in
``cache`` under ``stage_key``, the content hash of everything they depend on, written atomically
and checked against their recorded hash on load; an unreadable cached artifact is recomputed with
a one-line notice on stderr.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from functools import cached_property
from pathlib import Path

import numpy as np

from . import __version__
from .artifacts import content_hash, load_artifact, save_artifact
from .config import DriftConfig, RunConfig
from .errors import ConfigError, DriftlessError

STAGE_VERSION = 4  # bump when a stage's computation changes, so cached artifacts are recomputed

# The sections each cached stage depends on (beyond the gait library it is computed from).
STAGE_SECTIONS = {"gait_library": ("robot", "gaits"), "certificate": ("reduced", "certificate"),
                  "awaf": ("reduced", "certificate", "fit")}

# What each computed attribute of a Pipeline depends on: ``with_config`` keeps an attribute
# when none of its sections changed.
_DEPENDS = {
    "model": ("robot",),
    "library": ("robot", "gaits"),
    "stride_maps": ("robot", "gaits", "reduced"),
    "fixed_points": ("robot", "gaits", "reduced"),
    "waf": ("robot", "gaits", "reduced"),
    "nwa": ("robot", "gaits", "reduced"),
    "certificate": ("robot", "gaits", "reduced", "certificate"),
    "awaf_build": ("robot", "gaits", "reduced", "certificate", "fit"),
    "awaf": ("robot", "gaits", "reduced", "certificate", "fit"),
    "sway_margin": ("robot", "gaits", "reduced", "execute"),
}


def stage_key(stage: str, cfg: RunConfig, library_config: dict | None = None) -> dict:
    """The inputs a cached stage depends on; its cache file is named by their ``content_hash``.

    Args:
        stage: "gait_library", "certificate" or "awaf".
        cfg: the run configuration.
        library_config: the gait library's ``config()`` (for the stages after it).
    Returns:
        dict of the package and stage versions, the library's config and the stage's sections.
    """
    if stage not in STAGE_SECTIONS:
        raise ValueError(f"unknown stage {stage!r} (known: {sorted(STAGE_SECTIONS)})")
    key = {"driftless": __version__, "stage_version": STAGE_VERSION}
    if stage == "gait_library":
        from .gaits.optimize import initial_guess
        tpl, z0, beta0 = initial_guess()
        key["start"] = [tpl.to_dict(), z0.tolist(), beta0]
    else:
        key["library"] = library_config
    for name in STAGE_SECTIONS[stage]:
        key[name] = getattr(cfg, name).to_dict()
    return key


def artifact_dir() -> Path:
    """The default artifact cache: ``$DRIFTLESS_CACHE/artifacts`` (``~/.cache/driftless/artifacts``).

    Returns:
        Path.
    """
    from .control.codegen import cache_dir
    return cache_dir() / "artifacts"


def _stderr(line: str):
    print(line, file=sys.stderr)


class Pipeline:
    """Runs and caches the stages for one configuration.

    Args:
        cfg: the run configuration.
        library: a gait library (file, or a GaitLibrary) to use instead of the shipped or optimised one.
        cache: the artifact cache folder (default ``$DRIFTLESS_CACHE/artifacts``).
        progress: show progress bars.
        notice: where one-line notices go (default: stderr).
        robot_file: the --robot file, named in messages.
        engine: where sweeps run (``sweep.Engine``; default: in this process). It never changes a
            result, so it is not part of any cache key.
    """

    def __init__(self, cfg: RunConfig, library=None, cache: str | Path | None = None,
                 progress: bool = True, notice=_stderr, robot_file: str | None = None, engine=None):
        from .sweep import Engine
        self.cfg = cfg
        self.engine = engine or Engine()
        self.library_path = library
        self.cache = Path(cache) if cache else artifact_dir()
        self.progress = progress
        self.notice = notice
        self.robot_file = robot_file
        self.timings: dict[str, float] = {}

    # --- the cache ----------------------------------------------------------------------------
    def cache_path(self, stage: str) -> Path:
        """The cache file of a stage for this configuration.

        Args:
            stage: a key of ``STAGE_SECTIONS``.
        Returns:
            Path (it may not exist yet).
        """
        return self.cache / f"{stage}-{content_hash(self._stage_key(stage))}.json"

    def _stage_key(self, stage: str) -> dict:
        return stage_key(stage, self.cfg, None if stage == "gait_library" else self.library.config())

    def _cached(self, stage: str, compute, dump, load):
        key = self._stage_key(stage)
        path = self.cache / f"{stage}-{content_hash(key)}.json"
        t0 = time.perf_counter()
        if path.exists():
            try:
                out = load(load_artifact(path, stage, verify=True)["payload"])
                self.timings[stage] = time.perf_counter() - t0
                return out
            except (ConfigError, KeyError, TypeError, ValueError) as exc:
                why = str(exc).splitlines()[0].removeprefix(f"{path}: ")
                self.notice(f"driftless: cached {stage} {path.name} is unreadable ({why}); recomputing it")
        out = compute()
        save_artifact(path, stage, dump(out), key, make_parents=True)
        self.timings[stage] = time.perf_counter() - t0
        return out

    # --- stages -------------------------------------------------------------------------------
    @cached_property
    def model(self):
        """The BipedModel of ``cfg.robot``."""
        from .model.robot import BipedModel
        return BipedModel(self.cfg.robot)

    def _failure_record(self) -> Path:
        path = self.cache_path("gait_library")
        return path.with_name(path.stem + ".failed.json")

    def optimize_library(self):
        """Optimise a gait library for ``cfg.robot`` with ``cfg.gaits``; when M-bar of the optimum
        reaches outside the certified domain (Theorem 1 fails), refine it with the fixed points
        held closer (``gaits.refine_library``, up to ``[gaits] theorem1_refinements`` times). A
        failure is recorded in the cache under these inputs and reported again, without
        rerunning, until the record is deleted.

        Returns:
            GaitLibrary.
        Raises:
            DriftlessError: the optimisation failed now or earlier with these inputs.
        """
        from .gaits import optimize_library, refine_library
        failed = self._failure_record()
        if failed.exists():
            try:
                msg = load_artifact(failed, "gait_failure", verify=True)["payload"]["message"]
            except (ConfigError, KeyError, TypeError):
                msg = None  # unreadable record: try again
            if msg is not None:
                raise DriftlessError(f"{msg} (remembered from an earlier run with these inputs; delete "
                                     f"{failed} to try again)")
        t0 = time.perf_counter()
        g = self.cfg.gaits
        try:
            lib = optimize_library(self.model, g, self.progress, self.engine)
            for k in range(1, g.theorem1_refinements + 1):
                cert = Pipeline(self.cfg, lib, self.cache, False, self.notice, engine=self.engine).certificate
                if cert.theorem1_holds or cert.mbar_in_domain:  # only M-bar outside D is what closer z* fix
                    break
                self.notice(f"driftless: {cert.premise_failure(list(lib.names))}; refining the optimum with the "
                            f"fixed points closer (max_fixed_point_spread x {g.refine_spread_factor ** k:.3g}, "
                            f"{k} of at most {g.theorem1_refinements})")
                lib = refine_library(self.model, lib, g, g.refine_spread_factor ** k, self.progress, self.engine)
        except DriftlessError as exc:
            save_artifact(failed, "gait_failure", {"message": str(exc)}, self._stage_key("gait_library"),
                          make_parents=True)
            raise
        self.timings["gaits"] = time.perf_counter() - t0
        return lib

    def store_library(self, lib) -> Path:
        """Keep ``lib`` in the cache as the library of this robot and these gait settings (the
        cache holds one library per robot).

        Args:
            lib: a GaitLibrary made for ``cfg.robot``.
        Returns:
            The cache file.
        """
        if lib.robot != self.cfg.robot:
            raise ConfigError("store_library: the library was made for another robot", "library")
        return lib.save(self.cache_path("gait_library"), make_parents=True)

    @cached_property
    def library(self):
        """The gait library: ``--library``'s file, the shipped one (built-in robot and gait
        settings), or the one ``driftless gaits`` stored in the cache for this robot and these
        settings; never optimised silently."""
        from .gaits import GaitLibrary, GaitOptConfig, load_library
        from .model.params import RobotParams
        t0 = time.perf_counter()
        if isinstance(self.library_path, GaitLibrary):
            lib = self.library_path
        elif self.library_path:
            lib = load_library(self.library_path)
        elif self.cfg.robot == RobotParams() and self.cfg.gaits == GaitOptConfig():
            lib = load_library()
        else:
            lib = self._stored_library()
        if lib.robot != self.cfg.robot:
            raise ConfigError(f"the gait library was made for another robot (robot {lib.robot_hash}) than this "
                              f"run's (robot {content_hash(self.cfg.robot.to_dict())}); give the --robot it was "
                              "made for, or make one with driftless gaits --robot R --out FILE", "library")
        self.timings.setdefault("gaits", time.perf_counter() - t0)
        return lib

    def _stored_library(self):
        from .gaits import GaitLibrary
        path = self.cache_path("gait_library")
        if path.exists():
            try:
                load_artifact(path, "gait_library", verify=True)
                return GaitLibrary.load(path)
            except ConfigError as exc:
                self.notice(f"driftless: cached gait library {path.name} is unreadable "
                            f"({str(exc).removeprefix(f'{path}: ')})")
        robot = self.robot_file or "R"
        why = ""
        if self._failure_record().exists():
            why = " (the last driftless gaits run for it failed; see its message)"
        raise DriftlessError(f"no gait library for this robot: run driftless gaits --robot {robot} --out FILE{why}")

    @cached_property
    def stride_maps(self):
        """The reduced stride maps rho_p (15), one StrideMap per primitive."""
        r = self.cfg.reduced
        return self.library.stride_maps(self.model, r.steps_per_step, r.method)

    @cached_property
    def fixed_points(self) -> np.ndarray:
        """z*_p of each stride map at this configuration's RK4 grid, (P, 2) in rad/s."""
        return np.array([sm.fixed_point(z) for sm, z in zip(self.stride_maps, self.library.fixed_points)])

    @cached_property
    def event_feedback(self):
        """The event-based stride law of the library (``control.event_feedback``), designed by LQR
        on these stride maps with ``[execute]`` feedback_r and feedback_max_rad; None when
        ``[execute] event_feedback`` is off."""
        e = self.cfg.execute
        if not e.event_feedback:
            return None
        from .control.event_feedback import design_event_feedback
        r = self.cfg.reduced
        return design_event_feedback(self.model, self.library.gaits, self.fixed_points, e.feedback_r,
                                     e.feedback_max_rad, r.steps_per_step, r.method)

    @cached_property
    def waf(self):
        """WAF (17): the exact map of the stride maps as an action model."""
        from .arcs import WAF
        from .control.stride_map import StrideMaps
        r = self.cfg.reduced
        maps = StrideMaps(self.cfg.robot, self.library.gaits, r.steps_per_step, maps=self.stride_maps, method=r.method)
        return WAF(maps, tuple(self.library.names))

    @cached_property
    def certificate(self):
        """The certificate of Theorem 1 (cached)."""
        from .stability import Certificate, certify

        def compute():
            maps = [(lambda Z, p=p: self.waf.batch(p, Z).z_next) for p in range(len(self.library.names))]
            Js = [sm.jacobian(z) for sm, z in zip(self.stride_maps, self.fixed_points)]
            return certify(maps, list(self.fixed_points), Js, self.cfg.certificate)
        return self._cached("certificate", compute, lambda c: c.to_dict(), Certificate.from_dict)

    @cached_property
    def awaf_build(self):
        """The AWAF fits on the mesh of B_R near M-bar, with the mesh's findings (cached)."""
        from .arcs.fit import AwafBuild, build_awaf

        def compute():
            return build_awaf(self.waf.batch, self.fixed_points, self.cfg.fit, primitives=tuple(self.library.names),
                              progress=self.progress, certificate=self.certificate, engine=self.engine)
        return self._cached("awaf", compute, lambda b: b.to_dict(), AwafBuild.from_dict)

    @cached_property
    def awaf(self):
        """AWAF (18)."""
        return self.awaf_build.awaf

    @cached_property
    def nwa(self):
        """NWA (16)."""
        from .arcs import NWA
        return NWA.from_waf(self.waf.batch, self.fixed_points, tuple(self.library.names))

    def actions(self, name: str):
        """The action model called ``name``.

        Args:
            name: "nwa", "waf" or "awaf".
        Returns:
            The action model.
        """
        if name not in ("nwa", "waf", "awaf"):
            raise ConfigError(f"actions: expected nwa, waf or awaf, got {name!r}", "actions", name)
        return getattr(self, name)

    @property
    def dwell(self) -> int:
        """N_d of the certificate (strides)."""
        return int(self.certificate.N_d)

    def drift(self, config: DriftConfig | None = None):
        """Table I: the drift study.

        Args:
            config: the study's size and seed (default ``cfg.drift``).
        Returns:
            DriftResult.
        """
        from .experiments.drift import drift_study
        d = self.cfg.drift if config is None else config
        d.validate("drift.")
        awaf, nwa = self.awaf, self.nwa
        t0 = time.perf_counter()
        res = drift_study(self.waf.batch, nwa, awaf, self.fixed_points[0], d.sequences, d.length, d.seed,
                          self.dwell, len(self.library.names), engine=self.engine, progress=self.progress)
        self.timings["drift"] = time.perf_counter() - t0
        return res

    def full_order(self, n_samples: int | None = None):
        """The full-order closed loop with ``cfg.execute``'s gains and tolerances.

        Args:
            n_samples: samples recorded per phase (default ``cfg.execute.samples_per_phase``).
        Returns:
            FullOrderModel.
        """
        from .control.full_order import FullOrderModel
        return FullOrderModel.from_config(self.model, self.cfg.execute, n_samples, feedback=self.event_feedback)

    @cached_property
    def sway_margin(self) -> float:
        """The CoM's largest sway off the chord of its stride (m), from the primitives' orbits."""
        from .control.full_order import sway_margin
        return sway_margin(self.full_order(25), self.library.gaits, self.fixed_points)

    def planning_environment(self, env):
        """``env`` with its obstacles inflated by the robot radius plus the CoM sway.

        Args:
            env: the Environment.
        Returns:
            Environment.
        """
        return env.inflated_by(self.sway_margin, "the CoM sway of the gaits")

    def plan(self, env, actions: str = "awaf", seed: int | None = None):
        """RRT (Section V-B) with ``cfg.planner`` and the certificate's dwell time.

        Args:
            env: the Environment.
            actions: "nwa", "waf" or "awaf".
            seed: the planner's seed (default ``cfg.planner.seed``).
        Returns:
            Plan.
        """
        from .planning.rrt import plan as rrt_plan
        pc = self.cfg.planner if seed is None else self.cfg.replace(planner={"seed": seed}).planner
        cfg = dataclasses.replace(pc, dwell=max(pc.dwell, self.dwell))
        model = self.actions(actions)
        penv = self.planning_environment(env)
        t0 = time.perf_counter()
        out = rrt_plan(penv, model, self.fixed_points[0], cfg)
        self.timings[f"plan_{actions}"] = time.perf_counter() - t0
        return out

    def execute(self, plan, env=None, mode: str = "full"):
        """Run a plan and compare with its prediction.

        Args:
            plan: the Plan.
            env: its Environment, or None.
            mode: "full" (full-order dynamics), "reduced" (the exact reduced map) or "mujoco" (the
                controller on MuJoCo's plant, ``experiments.mujoco_execute``).
        Returns:
            Execution.
        """
        from .experiments.execute import execute_full, execute_reduced
        t0 = time.perf_counter()
        if mode == "full":
            out = execute_full(plan, env, self.full_order(), self.library.gaits)
        elif mode == "reduced":
            out = execute_reduced(plan, env, self.waf.batch)
        elif mode == "mujoco":
            from .experiments.mujoco_execute import MujocoWalker, execute_mujoco
            out = execute_mujoco(plan, env, MujocoWalker(self.model, self.cfg.execute, feedback=self.event_feedback),
                                 self.library.gaits)
        else:
            raise ConfigError(f"execute: mode must be 'full', 'reduced' or 'mujoco', got {mode!r}", "mode", mode)
        self.timings[f"execute_{mode}_{plan.action}"] = time.perf_counter() - t0
        return out

    def supervisor_inputs(self, env):
        """What the replanning supervisor plans with: AWAF, the spaces it checks its strides in
        and the planner's config. The spaces, in order of preference:
        ``env`` inflated by the sway margin, by ``[execute] replan_position_m`` (the deviation it
        tolerates) and by ``replan_clearance_m`` (what a disturbance adds within a stride before
        it can act); by the sway margin alone (the nominal planner's space); ``env`` itself. The
        planner's config has the certificate's dwell, ``[execute] replan_goal_bias`` and at most
        ``replan_max_iter`` iterations a search.

        Args:
            env: the Environment.
        Returns:
            (awaf, spaces, planner_config) for ``experiments.robustness.supervise``.
        """
        pc, ex = self.cfg.planner, self.cfg.execute
        spaces = (self.planning_environment(self._replanning_env(env)), self.planning_environment(env), env)
        replan_config = dataclasses.replace(pc, dwell=max(pc.dwell, self.dwell), goal_bias=ex.replan_goal_bias,
                                            max_iter=min(pc.max_iter, ex.replan_max_iter))
        return self.awaf, spaces, replan_config

    def _replanning_env(self, env):
        """``env`` with its obstacles inflated by ``[execute] replan_position_m``, the deviation the
        supervisor tolerates before it replans, plus ``replan_clearance_m``, the room it keeps for
        what a disturbance adds within one stride."""
        ex = self.cfg.execute
        return env.inflated_by(ex.replan_position_m + ex.replan_clearance_m,
                               "the supervisor's replanning threshold and clearance")

    def execute_supervised(self, plan, env, engine: str = "model"):
        """Run a plan under the stride-level replanning supervisor (``execute --replan``).

        Args:
            plan: the first Plan; env: its Environment; engine: "model" (our full-order dynamics)
                or "mujoco".
        Returns:
            (Execution with mode "full+replan" or "mujoco+replan", SupervisedWalk).
        """
        from .experiments.robustness import supervise
        t0 = time.perf_counter()
        if engine == "mujoco":
            from .experiments.mujoco_execute import MujocoWalker
            fo = MujocoWalker(self.model, self.cfg.execute, feedback=self.event_feedback)
        else:
            fo = self.full_order()
        walk = supervise(plan, env, fo, self.library.gaits, {}, self.cfg.execute, *self.supervisor_inputs(env))
        mode = ("mujoco" if engine == "mujoco" else "full") + "+replan"
        ex = walk.execution(plan, mode)
        self.timings[f"execute_{mode}_{plan.action}"] = time.perf_counter() - t0
        return ex, walk

    def robustness_run(self, env, policy: str, actions: str = "awaf"):
        """The plan a robustness policy executes, and the supervisor's inputs.

        For "replan" the supervisor lets the CoM stray up to ``[execute] replan_position_m`` from
        its prediction, so the plan (and every replan) keeps that much, plus ``replan_clearance_m``,
        more clear of obstacles.

        Args:
            env: the Environment; policy: "open-loop" or "replan"; actions: the plan's actions.
        Returns:
            (plan, replan): replan is None for "open-loop", else (awaf, spaces,
            planner_config) for ``experiments.robustness.supervise``.
        Raises:
            DriftlessError: no plan found.
        """
        replan, plan_env = None, env
        if policy == "replan":
            plan_env, replan = self._replanning_env(env), self.supervisor_inputs(env)
        plan = self.plan(plan_env, actions)
        if not plan.found:
            raise DriftlessError(f"no {actions} plan found in '{env.name}' within {plan.iterations} iterations; "
                                 "nothing to execute")
        return plan, replan

    def with_config(self, **changes) -> "Pipeline":
        """The same pipeline with some sections changed; stages that do not depend on them are
        shared, not recomputed.

        Args:
            changes: as ``RunConfig.replace``.
        Returns:
            Pipeline (same cache, library file and progress setting).
        """
        cfg = self.cfg.replace(**changes)
        other = Pipeline(cfg, self.library_path, self.cache, self.progress, self.notice, self.robot_file,
                         self.engine)
        changed = {f.name for f in dataclasses.fields(cfg) if getattr(cfg, f.name) != getattr(self.cfg, f.name)}
        for name, deps in _DEPENDS.items():
            if name in self.__dict__ and not changed.intersection(deps):
                other.__dict__[name] = self.__dict__[name]
        return other

    def reproduce(self, out_dir: str | Path, env, log=print) -> Path:
        """Every stage, the paper's figures and the report (``driftless reproduce``).

        Args:
            out_dir: the report's folder (created).
            env: the Environment of the planning figure.
            log: where progress lines go.
        Returns:
            The path of report.md (report.html beside it).
        """
        from .arcs.fit import PAPER_FIT
        from .experiments.report import Reproduction, write_report
        from .experiments.robustness import POLICIES, robustness_curves
        from .viz.replay import write_replay
        t_all = time.perf_counter()
        log("[1/9] gait library")
        lib = self.library
        log("[2/9] certificate (Lyapunov, SOS, Theorem 1)")
        cert = self.certificate
        log("[3/9] AWAF fits on the mesh of B_R")
        build = self.awaf_build
        log("[4/9] Table I drift study")
        drift = self.drift()
        paper_mode = self.with_config(fit=dict(basis=PAPER_FIT.basis, degrees=PAPER_FIT.degrees))
        drift_paper = paper_mode.drift()
        self.timings["drift_paper_degrees"] = paper_mode.timings.get("drift", 0.0)
        log(f"[5/9] planning in the '{env.name}' environment (AWAF and NWA)")
        runs = {}
        for name in ("awaf", "nwa"):
            pl = self.plan(env, name)
            ex = None
            if pl.found:
                log(f"      executing the {name.upper()} plan ({pl.strides} strides) on the full-order dynamics")
                ex = self.execute(pl, env, "full")
            runs[name] = (pl, ex)
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        replay = None
        if runs["awaf"][1] is not None:
            log("      writing the 3D replay of the AWAF plan (walk.html)")
            t0 = time.perf_counter()
            replay = write_replay(self.model, lib.gaits, lib.names, self.cfg.execute, runs["awaf"][0], env,
                                  out / "walk.html", feedback=self.event_feedback)
            self.timings["replay"] = time.perf_counter() - t0
        curves, skipped, rc = None, "", self.cfg.report
        if rc.trials:
            log(f"[6/9] robustness curves ({self.cfg.report.trials} trials a point; [report] trials = 0 skips them)")
            try:
                runs_by_policy = {p: self.robustness_run(env, p) for p in POLICIES}
            except DriftlessError as exc:  # no plan to execute: the rest of the report stands
                skipped = f"robustness curves skipped: {exc}"
                log(f"      {skipped}")
            else:
                curves = robustness_curves(self.cfg.robot, lib.gaits, self.cfg.execute, runs_by_policy, env,
                                           self.cfg.report, self.engine, self.progress, self.event_feedback)
                self.timings["robustness"] = curves.wall_s
        polar = None
        if rc.polar_directions:
            from .experiments.push import survivable_push
            log(f"[7/9] largest survivable push of each primitive in {rc.polar_directions} directions "
                "([report] polar_directions = 0 skips it)")
            t0 = time.perf_counter()
            polar = [survivable_push(self.cfg.robot, g, self.cfg.execute, z, g.name, rc.polar_directions,
                                     rc.polar_phases, rc.polar_strides, rc.polar_max_ns, rc.polar_tol_ns, self.engine,
                                     self.progress, self.event_feedback)
                     for g, z in zip(lib.gaits, self.fixed_points)]
            self.timings["survivable_push"] = time.perf_counter() - t0
        mujoco = None
        if self.cfg.report.mujoco and runs["awaf"][1] is not None:
            from .experiments.mujoco_execute import mujoco_study
            log(f"[8/9] MuJoCo: R1 for {self.cfg.report.mujoco_strides} strides, the AWAF plan open loop and "
                "replanned ([report] mujoco = false skips it)")
            mujoco = mujoco_study(self.model, lib.gaits, lib.reports[0].z_star, self.cfg.execute, runs["awaf"][0],
                                  env, self.supervisor_inputs(env), self.cfg.report.mujoco_strides, self.event_feedback)
            self.timings["mujoco"] = mujoco.wall_s
        log("[9/9] report")
        self.timings["total"] = time.perf_counter() - t_all
        rep = Reproduction(self.cfg.robot, lib, cert, build, self.cfg.fit, drift, drift_paper, env, runs,
                           dict(self.timings), replay, curves, skipped, mujoco, polar)
        return write_report(rep, out)
