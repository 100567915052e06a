"""The stages wired together, with the artifact cache (docs/architecture.md §1):

RobotParams -> BipedModel -> GaitLibrary -> Certificate -> AWAF -> drift study / plans -> walks.

``Pipeline`` holds a ``RunConfig`` and computes each stage on first use by calling the stage's own
function with exactly what it needs; it computes nothing itself. The expensive artifacts (a gait
library for a non-shipped robot or configuration, the certificate, the AWAF fits) are cached by
``cache.ArtifactCache`` under ``cache.stage_key``.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from functools import cached_property
from pathlib import Path

import numpy as np

from .arcs import NWA, WAF
from .arcs.fit import PAPER_FIT, AwafBuild, build_awaf
from .artifacts import content_hash, load_artifact, save_artifact
from .cache import STAGE_SECTIONS, ArtifactCache, artifact_dir, stage_key, study_key
from .config import DriftConfig, RunConfig
from .control.event_feedback import design_event_feedback
from .control.stride_map import StrideMaps
from .errors import ConfigError, DriftlessError
from .experiments.drift import drift_study
from .experiments.execute import execute_reduced
from .experiments.mujoco_study import mujoco_study
from .experiments.moving import moving_curves, scene_variants
from .experiments.push import SurvivableConfig, survivable_push
from .experiments.report import Reproduction, write_report
from .experiments.robustness import Supervision, robustness_curves
from .gaits import GaitLibrary, GaitOptConfig, load_library, optimize_library, refine_library
from .model.params import RobotParams
from .model.robot import BipedModel
from .planning.plan import ACTIONS
from .planning.rrt import plan as rrt_plan
from .policy import OpenLoop, SupervisorInputs, run
from .policy.navigator import Navigation, RecedingHorizon, horizon_as_plan, root_plan
from .schema import check_choice
from .stability import Certificate, certify
from .sweep import Engine
from .viz.replay import write_replay
from .walk import WalkerSpec, sway_margin

__all__ = ["Pipeline", "RunConfig", "stage_key", "STAGE_SECTIONS", "artifact_dir"]

# What each computed attribute of a Pipeline depends on ("section" or "section.field"):
# ``with_config`` keeps an attribute when none of them changed.
_CLOSED_LOOP = tuple(f"execute.{f}" for f in ("kp", "kd", "rtol", "atol", "friction", "min_touchdown_progress",
                                               "max_cop_m", "max_torque_nm"))
_DEPENDS = {
    "model": ("robot",),
    "library": ("robot", "gaits"),
    "stride_maps": ("robot", "gaits", "reduced"),
    "fixed_points": ("robot", "gaits", "reduced"),
    "waf": ("robot", "gaits", "reduced"),
    "nwa": ("robot", "gaits", "reduced"),
    "event_feedback": ("robot", "gaits", "reduced", "feedback"),
    "certificate": ("robot", "gaits", "reduced", "certificate"),
    "awaf_build": ("robot", "gaits", "reduced", "certificate", "fit"),
    "awaf": ("robot", "gaits", "reduced", "certificate", "fit"),
    "sway_margin": ("robot", "gaits", "reduced", "feedback", *_CLOSED_LOOP),
}


FIXED_POINT_AGREEMENT = 1e-4  # rad/s: a library's z* against Newton's on this grid (they differ by ~3e-7)


def _stderr(line: str):
    print(line, file=sys.stderr)


def changed_settings(a: RunConfig, b: RunConfig) -> set[str]:
    """The sections, and "section.field" names, that differ between two configurations."""
    out = set()
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x != y:
            out.add(f.name)
            if dataclasses.is_dataclass(x) and f.name != "robot":
                out |= {f"{f.name}.{g.name}" for g in dataclasses.fields(x) if getattr(x, g.name) != getattr(y, g.name)}
    return out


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
        self.cfg = cfg
        self.engine = engine or Engine()
        self.library_path = library
        self.cache = Path(cache) if cache else artifact_dir()
        if self.cache.exists() and not self.cache.is_dir():
            raise ConfigError(f"--cache {self.cache}: is a file, not a folder", "--cache", str(self.cache))
        self.store = ArtifactCache(self.cache, notice)
        self.progress, self.notice, self.robot_file = progress, notice, robot_file
        self.timings: dict[str, float] = {}

    # --- the cache ----------------------------------------------------------------------------
    def cache_path(self, stage: str) -> Path:
        """The cache file of a stage for this configuration (it may not exist yet).

        Args:
            stage: a key of ``STAGE_SECTIONS``.
        """
        return self.store.path(stage, self._stage_key(stage))

    def _stage_key(self, stage: str) -> dict:
        return stage_key(stage, self.cfg, None if stage == "gait_library" else self.library.config())

    def _cached(self, stage: str, compute, dump, load):
        out, self.timings[stage] = self.store.get(stage, self._stage_key(stage), compute, dump, load)
        return out

    def _study(self, name: str, compute, *inputs):
        """A report study, cached on the whole config, the library, ``inputs`` and the code."""
        out, self.timings[name] = self.store.study(name, study_key(name, self.cfg, self.library, *inputs), compute)
        return out

    # --- stages -------------------------------------------------------------------------------
    @cached_property
    def model(self) -> BipedModel:
        """The BipedModel of ``cfg.robot``."""
        return BipedModel(self.cfg.robot)

    def _failure_record(self) -> Path:
        path = self.cache_path("gait_library")
        return path.with_name(path.stem + ".failed.json")

    def optimize_library(self) -> GaitLibrary:
        """Optimise a gait library for ``cfg.robot`` with ``cfg.gaits``; when M-bar of the optimum
        reaches outside the certified domain (Theorem 1 fails), refine it with the fixed points
        held closer (``gaits.refine_library``, up to ``[gaits] theorem1_refinements`` times). A
        failure is recorded in the cache under these inputs and reported again, without
        rerunning, until the record is deleted.

        Raises:
            DriftlessError: the optimisation failed now or earlier with these inputs.
        """
        failed = self._failure_record()
        if failed.exists():
            try:
                msg = load_artifact(failed, "gait_failure", verify=True)["payload"]["message"]
            except (ConfigError, KeyError, TypeError):
                msg = None  # unreadable record: try again
            if msg is not None:
                raise DriftlessError(f"{msg} (remembered from an earlier run with these inputs; delete "
                                     f"{failed} to try again)")
        t0, g = time.perf_counter(), self.cfg.gaits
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

    def store_library(self, lib: GaitLibrary) -> Path:
        """Keep ``lib`` in the cache as the library of this robot and these gait settings (one
        library per robot); returns the cache file."""
        if lib.robot != self.cfg.robot:
            raise ConfigError("store_library: the library was made for another robot", "library")
        return lib.save(self.cache_path("gait_library"), make_parents=True)

    @cached_property
    def library(self) -> GaitLibrary:
        """The gait library: ``--library``'s file, the shipped one (built-in robot and gait
        settings), or the one ``driftless gaits`` stored in the cache for this robot and these
        settings; never optimised silently."""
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

    def _stored_library(self) -> GaitLibrary:
        path = self.cache_path("gait_library")
        if path.exists():
            try:
                load_artifact(path, "gait_library", verify=True)
                return GaitLibrary.load(path)
            except ConfigError as exc:
                self.notice(f"driftless: cached gait library {path.name} is unreadable "
                            f"({str(exc).removeprefix(f'{path}: ')})")
        why = " (the last driftless gaits run for it failed; see its message)" if self._failure_record().exists() else ""
        raise DriftlessError(f"no gait library for this robot: run driftless gaits --robot {self.robot_file or 'R'} "
                             f"--out FILE{why}")

    @cached_property
    def stride_maps(self):
        """The reduced stride maps rho_p (15), one StrideMap per primitive."""
        r = self.cfg.reduced
        return self.library.stride_maps(self.model, r.steps_per_step, r.method)

    @cached_property
    def fixed_points(self) -> np.ndarray:
        """z*_p of each stride map at this configuration's grid, (P, 2) in rad/s, by Newton from
        the library's; a library whose recorded z* is not its gait's fixed point is refused."""
        lib = self.library
        out = np.array([sm.fixed_point(z) for sm, z in zip(self.stride_maps, lib.fixed_points)])
        for name, z, mine in zip(lib.names, lib.fixed_points, out):
            if np.max(np.abs(z - mine)) > FIXED_POINT_AGREEMENT:
                where = f"{self.library_path}: " if isinstance(self.library_path, (str, Path)) else ""
                raise ConfigError(f"{where}the gait library's z* of {name}, {np.round(z, 6).tolist()}, is not its gait's "
                                  f"fixed point ({np.round(mine, 6).tolist()}): the library was edited", "library")
        return out

    @cached_property
    def event_feedback(self):
        """The event-based stride law (``control.event_feedback``), designed by LQR on these stride
        maps with ``[feedback]``; None when ``[feedback] event_feedback`` is off."""
        fb, r = self.cfg.feedback, self.cfg.reduced
        if not fb.event_feedback:
            return None
        return design_event_feedback(self.model, self.library.gaits, self.fixed_points, fb.feedback_r,
                                     fb.feedback_max_rad, r.steps_per_step, r.method)

    @cached_property
    def waf(self) -> WAF:
        """WAF (17): the exact map of the stride maps as an action model."""
        r = self.cfg.reduced
        maps = StrideMaps(self.cfg.robot, self.library.gaits, r.steps_per_step, maps=self.stride_maps, method=r.method)
        return WAF(maps, tuple(self.library.names))

    @cached_property
    def certificate(self) -> Certificate:
        """The certificate of Theorem 1 (cached)."""
        def compute():
            maps = [(lambda Z, p=p: self.waf.batch(p, Z).z_next) for p in range(len(self.library.names))]
            Js = [sm.jacobian(z) for sm, z in zip(self.stride_maps, self.fixed_points)]
            return certify(maps, list(self.fixed_points), Js, self.cfg.certificate)
        return self._cached("certificate", compute, lambda c: c.to_dict(), Certificate.from_dict)

    @cached_property
    def awaf_build(self) -> AwafBuild:
        """The AWAF fits on the mesh of B_R near M-bar, with the mesh's findings (cached)."""
        def compute():
            return build_awaf(self.waf.batch, self.fixed_points, self.cfg.fit, primitives=tuple(self.library.names),
                              progress=self.progress, certificate=self.certificate, engine=self.engine)
        return self._cached("awaf", compute, lambda b: b.to_dict(), AwafBuild.from_dict)

    @cached_property
    def awaf(self):
        """AWAF (18)."""
        return self.awaf_build.awaf

    @cached_property
    def nwa(self) -> NWA:
        """NWA (16)."""
        return NWA.from_waf(self.waf.batch, self.fixed_points, tuple(self.library.names))

    def actions(self, name: str):
        """The action model called ``name`` ("nwa", "waf" or "awaf")."""
        check_choice("actions", name, ACTIONS)
        return getattr(self, name)

    @property
    def dwell(self) -> int:
        """N_d of the certificate (strides)."""
        return int(self.certificate.N_d)

    def drift(self, config: DriftConfig | None = None):
        """Table I: the drift study with ``config`` (default ``cfg.drift``); returns DriftResult."""
        d = self.cfg.drift if config is None else config
        d.validate("drift.")
        awaf, nwa = self.awaf, self.nwa
        t0 = time.perf_counter()
        res = drift_study(self.waf.batch, nwa, awaf, self.fixed_points[0], d.sequences, d.length, d.seed,
                          self.dwell, len(self.library.names), engine=self.engine, progress=self.progress)
        self.timings["drift"] = time.perf_counter() - t0
        return res

    # --- walks --------------------------------------------------------------------------------
    def walker_spec(self, engine: str = "model", samples: int | None = None) -> WalkerSpec:
        """The walker of this configuration: the robot's controller, ``[execute]``, ``[mujoco]``,
        the event-based law and ``[recovery]``, on ``engine`` ("model" or "mujoco"), recording ``samples`` per
        phase on the model (default ``[execute] samples_per_phase``; 0: the integrator's steps)."""
        return WalkerSpec(self.cfg.robot, self.cfg.execute, None, engine, samples, self.event_feedback,
                          self.cfg.mujoco, recovery=self.cfg.recovery)

    @cached_property
    def sway_margin(self) -> float:
        """The CoM's largest sway off the chord of its stride (m), from the primitives' orbits."""
        return sway_margin(self.walker_spec(samples=25).build(), self.library.gaits, self.fixed_points)

    def planning_environment(self, env):
        """``env`` with its obstacles inflated by the robot radius plus the CoM sway."""
        return env.inflated_by(self.sway_margin, "the CoM sway of the gaits")

    def plan(self, env, actions: str = "awaf", seed: int | None = None):
        """RRT (Section V-B) in ``env`` over ``actions`` with ``cfg.planner`` (``seed`` overriding
        its seed) and the certificate's dwell time; returns the Plan."""
        pc = self.cfg.planner if seed is None else self.cfg.replace(planner={"seed": seed}).planner
        cfg = dataclasses.replace(pc, dwell=max(pc.dwell, self.dwell))
        model = self.actions(actions)
        penv = self.planning_environment(env)
        t0 = time.perf_counter()
        out = rrt_plan(penv, model, self.fixed_points[0], cfg)
        self.timings[f"plan_{actions}"] = time.perf_counter() - t0
        return out

    def execute(self, plan, env=None, mode: str = "full", replan: bool = False):
        """Walk a plan and compare with its prediction.

        Args:
            plan: the Plan; env: its Environment (needed with ``replan``), or None.
            mode: "full" (the full-order model), "reduced" (the exact reduced map) or "mujoco" (the
                controller on MuJoCo's plant).
            replan: walk under the replanning supervisor (not with "reduced").
        Returns:
            Execution (mode "full", "reduced", "mujoco", "full+replan" or "mujoco+replan").
        """
        if mode not in ("full", "reduced", "mujoco"):
            raise ConfigError(f"execute: mode must be 'full', 'reduced' or 'mujoco', got {mode!r}", "mode", mode)
        t0 = time.perf_counter()
        if mode == "reduced":
            out = execute_reduced(plan, env, self.waf.batch)
        else:
            walker = self.walker_spec("mujoco" if mode == "mujoco" else "model").build()
            gaits = self.library.gaits
            policy = self.supervision(env).policy(gaits) if replan else OpenLoop(gaits)
            out = run(plan, env, walker, policy, None, mode + ("+replan" if replan else ""))
        self.timings[f"execute_{out.mode}_{plan.action}"] = time.perf_counter() - t0
        return out

    def supervision(self, env) -> Supervision:
        """The replanning supervisor's inputs and ``[supervisor]`` settings. Its spaces, in order
        of preference: ``env`` inflated by the sway margin, by ``replan_position_m`` (the
        deviation it tolerates) and by ``replan_clearance_m`` (what a disturbance adds within a
        stride before it can act); by the sway margin alone (the nominal planner's space); ``env``
        itself. Its searches have the certificate's dwell, ``replan_goal_bias`` and at most
        ``replan_max_iter`` iterations."""
        pc, sv = self.cfg.planner, self.cfg.supervisor
        spaces = (self.planning_environment(self._replanning_env(env)), self.planning_environment(env), env)
        searches = dataclasses.replace(pc, dwell=max(pc.dwell, self.dwell), goal_bias=sv.replan_goal_bias,
                                       max_iter=min(pc.max_iter, sv.replan_max_iter))
        return Supervision(SupervisorInputs(self.awaf, spaces, searches), sv)

    def _replanning_env(self, env):
        """``env`` with its obstacles inflated by ``[supervisor] replan_position_m`` (the deviation
        tolerated before a replan) plus ``replan_clearance_m`` (room for what a disturbance adds
        within one stride)."""
        sv = self.cfg.supervisor
        return env.inflated_by(sv.replan_position_m + sv.replan_clearance_m,
                               "the supervisor's replanning threshold and clearance")

    def robustness_run(self, env, policy: str, actions: str = "awaf"):
        """(plan, inputs) of a robustness policy: "open-loop", a plan and None; "replan", a plan
        that keeps ``replan_position_m + replan_clearance_m`` more clear of obstacles, as every
        replan does, and the ``Supervision``; "horizon", the 0-stride root at the start and the
        ``Navigation``. In a scene with movers a plan is made with them standing where they are
        at t = 0 (the baseline's view).

        Raises:
            DriftlessError: no plan found.
        """
        if policy == "horizon":
            return root_plan(env, self.fixed_points[0]), self.navigation()
        supervision, plan_env = None, env
        if policy == "replan":
            plan_env, supervision = self._replanning_env(env), self.supervision(env)
        plan = self.plan(plan_env.at(0.0), actions)
        if not plan.found:
            raise DriftlessError(f"no {actions} plan found in '{env.name}' within {plan.iterations} iterations; "
                                 "nothing to execute")
        return plan, supervision

    def navigation(self) -> Navigation:
        """What the receding-horizon navigator plans with (``policy.navigator``): AWAF, the sway
        margin, each primitive's stride time on its orbit, the certificate's dwell, ``[horizon]``
        and ``[planner]`` sensing."""
        pc = self.cfg.planner
        return Navigation(self.awaf, self.sway_margin, tuple(r.stride_time_s for r in self.library.reports),
                          max(pc.dwell, self.dwell), self.cfg.horizon, pc.sensing, pc.sensing_range_m)

    def first_horizon(self, env):
        """The receding-horizon planner's first plan from ``env``'s start at t = 0 (``driftless
        plan`` in a scene with movers): (Plan marked ``horizon``, HorizonPlan)."""
        policy = RecedingHorizon(self.library.gaits, self.navigation())
        z0 = self.fixed_points[0]
        policy.start(root_plan(env, z0), env)
        t0 = time.perf_counter()
        hp = policy.plan_from(env.start_pose, z0, 0.0)
        wall = time.perf_counter() - t0
        return horizon_as_plan(hp, env, self.cfg.planner, wall), hp

    def navigate(self, env, engine: str = "model"):
        """Walk ``env`` with the receding-horizon navigator (``driftless navigate``): a walk from
        the start, planned H strides ahead at every stride.

        Args:
            env: the scene (moving or not); engine: "model" or "mujoco".
        Returns:
            Execution (mode "full+horizon" or "mujoco+horizon").
        """
        policy = RecedingHorizon(self.library.gaits, self.navigation())
        root = root_plan(env, self.fixed_points[0])
        t0 = time.perf_counter()
        walker = self.walker_spec(engine).build()
        out = run(root, env, walker, policy, None, ("mujoco" if engine == "mujoco" else "full") + "+horizon")
        self.timings[f"navigate_{engine}"] = time.perf_counter() - t0
        return out

    def with_config(self, **changes) -> "Pipeline":
        """The same pipeline with some sections changed (as ``RunConfig.replace``); stages that do
        not depend on what changed are shared, not recomputed."""
        cfg = self.cfg.replace(**changes)
        other = Pipeline(cfg, self.library_path, self.cache, self.progress, self.notice, self.robot_file,
                         self.engine)
        changed = changed_settings(self.cfg, cfg)
        for name, deps in _DEPENDS.items():
            if name in self.__dict__ and not changed.intersection(deps):
                other.__dict__[name] = self.__dict__[name]
        return other

    # --- the report ---------------------------------------------------------------------------
    def moving_curves(self, env):
        """The report's moving-obstacles study in ``env`` (``experiments.moving``): the navigator
        ("horizon") and its baseline ("replan") on each variant of ``[report] moving_speeds`` and
        ``moving_counts``, ``moving_trials`` trials a point. Returns MovingCurves."""
        rc = self.cfg.report

        def compute():
            variants = scene_variants(env, rc.moving_speeds, rc.moving_counts)
            runs = {key: {p: self.robustness_run(v, p) for p in ("horizon", "replan")} for key, v in variants.items()}
            return moving_curves(self.walker_spec(), self.library.gaits, variants, runs, rc.moving_trials, rc.seed,
                                 self.library.reports[0].speed_mps, self.engine, self.progress)
        return self._study("moving", compute, env)

    def reproduce(self, out_dir: str | Path, env, log=print, moving_env=None) -> Path:
        """Every stage, the paper's figures and the report (``driftless reproduce``) in ``out_dir``
        (created), the planning figures in ``env``, the moving-obstacles study in ``moving_env``
        (None leaves it out); progress lines go to ``log``. Returns the path of report.md
        (report.html beside it)."""
        t_all, lib, rc = time.perf_counter(), None, self.cfg.report
        for i, (what, stage) in enumerate((("gait library", "library"), ("certificate (Lyapunov, SOS, Theorem 1)",
                                                                          "certificate"),
                                           ("AWAF fits on the mesh of B_R", "awaf_build")), 1):
            log(f"[{i}/10] {what}")
            getattr(self, stage)
        lib = self.library
        log("[4/10] Table I drift study")
        drift = self.drift()
        paper_mode = self.with_config(fit=dict(basis=PAPER_FIT.basis, degrees=PAPER_FIT.degrees))
        drift_paper = paper_mode.drift()
        self.timings["drift_paper_degrees"] = paper_mode.timings.get("drift", 0.0)
        log(f"[5/10] planning in the '{env.name}' environment (AWAF and NWA)")
        runs = {name: self.plan(env, name) for name in ("awaf", "nwa")}
        for name, pl in runs.items():
            if pl.found:
                log(f"      executing the {name.upper()} plan ({pl.strides} strides) on the full-order dynamics")
            runs[name] = (pl, self.execute(pl, env, "full") if pl.found else None)
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        walked, replay = runs["awaf"][1], None
        if walked is not None and walked.strides:
            log("      writing the 3D replay of the AWAF walk (walk.html)")
            replay = write_replay(walked, runs["awaf"][0], env, lib.names, out / "walk.html")
        curves, skipped = None, ""
        if rc.trials:
            log(f"[6/10] robustness curves ({rc.trials} trials a point; [report] trials = 0 skips them)")
            try:
                runs_by_policy = {p: self.robustness_run(env, p) for p in ("open-loop", "replan")}
            except DriftlessError as exc:  # no plan to execute: the rest of the report stands
                skipped = f"robustness curves skipped: {exc}"
                log(f"      {skipped}")
            else:
                curves = self._study("robustness", lambda: robustness_curves(
                    self.walker_spec(), lib.gaits, runs_by_policy, env, rc, self.engine, self.progress), env)
        polar = None
        if rc.polar_directions:
            log(f"[7/10] largest survivable push of each primitive in {rc.polar_directions} directions "
                "([report] polar_directions = 0 skips it)")
            search = SurvivableConfig(rc.polar_directions, rc.polar_phases, rc.polar_strides, rc.polar_max_ns,
                                      rc.polar_tol_ns, rc.polar_search)
            polar = self._study("survivable_push", lambda: [
                survivable_push(self.walker_spec(samples=0), g, z, g.name, search, self.engine, self.progress)
                for g, z in zip(lib.gaits, self.fixed_points)])
        mujoco = None
        if rc.mujoco and walked is not None:
            log(f"[8/10] MuJoCo: R1 for {rc.mujoco_strides} strides, the AWAF plan open loop and replanned "
                "([report] mujoco = false skips it)")
            mujoco = self._study("mujoco", lambda: mujoco_study(
                self.walker_spec("mujoco"), lib.gaits, lib.reports[0].z_star, runs["awaf"][0], env,
                self.supervision(env), rc.mujoco_strides), env, runs["awaf"][0].to_dict())
        moving = None
        if rc.moving_trials and moving_env is not None:
            log(f"[9/10] walking among moving obstacles in '{moving_env.name}' ({rc.moving_trials} trials a point; "
                "[report] moving_trials = 0 skips it)")
            moving = self.moving_curves(moving_env)
        log("[10/10] report")
        self.timings["total"] = time.perf_counter() - t_all
        rep = Reproduction(self.cfg.robot, lib, self.certificate, self.awaf_build, self.cfg.fit, drift, drift_paper, env,
                           runs, dict(self.timings), replay, curves, skipped, mujoco, polar, moving)
        return write_report(rep, out)
