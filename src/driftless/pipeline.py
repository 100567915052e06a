"""The pipeline of DESIGN §1 with cached, hashed artifacts:

RobotParams -> BipedModel -> GaitLibrary -> Certificate -> AWAF -> drift study / plans -> execution.

Each stage is keyed by the content hash of its configuration and of the artifacts it is computed
from; results are written atomically to the cache folder and reused while fresh.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .artifacts import content_hash, load_artifact, save_artifact
from .config import RobotParams, dataclass_dict, load_dataclass, read_toml
from .errors import ConfigError, DriftlessError


@dataclass(frozen=True)
class ReducedConfig:
    steps_per_step: int = 40  # RK4 steps in theta per step of the zero dynamics

    def validate(self, prefix: str = ""):
        if self.steps_per_step < 4:
            raise ConfigError(f"{prefix}steps_per_step: must be >= 4, got {self.steps_per_step}",
                              prefix + "steps_per_step", self.steps_per_step)


@dataclass(frozen=True)
class DriftConfig:
    sequences: int = 50
    length: int = 100
    seed: int = 0

    def validate(self, prefix: str = ""):
        for n in ("sequences", "length"):
            if getattr(self, n) < 1:
                raise ConfigError(f"{prefix}{n}: must be >= 1, got {getattr(self, n)}", prefix + n,
                                  getattr(self, n))


@dataclass(frozen=True)
class ExecConfig:
    """Full-order execution: PD gains on the outputs, integrator tolerances, friction limit."""

    kp: float = 100.0
    kd: float = 20.0
    rtol: float = 1e-9
    atol: float = 1e-10
    friction: float = 0.7
    samples_per_phase: int = 8

    def validate(self, prefix: str = ""):
        for n in ("rtol", "atol", "friction"):
            if not getattr(self, n) > 0:
                raise ConfigError(f"{prefix}{n}: must be positive", prefix + n, getattr(self, n))


def _sections():
    from .arcs.fit import FitConfig
    from .gaits.optimize import GaitOptConfig
    from .planning.rrt import PlannerConfig
    from .stability.config import CertificateConfig
    return {"robot": RobotParams, "gaits": GaitOptConfig, "reduced": ReducedConfig,
            "certificate": CertificateConfig, "fit": FitConfig, "drift": DriftConfig,
            "planner": PlannerConfig, "execute": ExecConfig}


@dataclass(frozen=True)
class RunConfig:
    sections: dict = field(default_factory=dict)

    def __getattr__(self, name):
        secs = object.__getattribute__(self, "sections")
        if name in secs:
            return secs[name]
        raise AttributeError(name)

    @classmethod
    def load(cls, path: str | Path | None = None, robot: str | Path | None = None) -> "RunConfig":
        data = read_toml(path) if path else {}
        kinds = _sections()
        unknown = set(data) - set(kinds)
        if unknown:
            raise ConfigError(f"{path}: unknown section(s) {sorted(unknown)} (known: {sorted(kinds)})",
                              sorted(unknown)[0])
        secs = {}
        for name, kind in kinds.items():
            d = data.get(name, {})
            if not isinstance(d, dict):
                raise ConfigError(f"{path}: [{name}] must be a table", name)
            try:
                obj = kind.from_dict(d) if hasattr(kind, "from_dict") and name != "robot" else \
                    load_dataclass(kind, d, prefix=f"{name}.")
                if hasattr(obj, "validate"):
                    obj.validate(f"{name}.")
            except ConfigError as exc:
                msg = str(exc) if str(exc).startswith(f"{name}.") else f"[{name}] {exc}"
                raise ConfigError(f"{path}: {msg}", exc.field, exc.value) from None
            secs[name] = obj
        if robot is not None:
            secs["robot"] = RobotParams.from_toml(robot)
        return cls(secs)


def _asdict(obj) -> dict:
    return obj.to_dict() if hasattr(obj, "to_dict") else dataclass_dict(obj)


STAGE_VERSION = 2  # bump when a stage's computation changes, so cached artifacts are recomputed


def _mask(arc, keep):
    from .arcs.base import ArcBatch
    return ArcBatch(arc.z_next, arc.dq1, arc.l, arc.s, arc.ok & keep)


class Pipeline:
    """Runs and caches the stages for one configuration."""

    def __init__(self, cfg: RunConfig, library: str | Path | None = None, cache: str | Path | None = None,
                 progress: bool = True):
        from .control.codegen import cache_dir
        self.cfg = cfg
        self.library_path = library
        self.cache = Path(cache) if cache else cache_dir() / "artifacts"
        self.progress = progress
        self.timings: dict[str, float] = {}

    @classmethod
    def from_args(cls, args) -> "Pipeline":
        cfg = RunConfig.load(getattr(args, "config", None), getattr(args, "robot", None))
        return cls(cfg, getattr(args, "library", None), getattr(args, "cache", None),
                   not getattr(args, "quiet", False))

    # --- caching -----------------------------------------------------------------------------
    def _cached(self, kind: str, key: dict, compute, dump, load):
        path = self.cache / f"{kind}-{content_hash(key)}.json"
        t0 = time.perf_counter()
        if path.is_file():
            try:
                out = load(load_artifact(path, kind)["payload"])
                self.timings[kind] = time.perf_counter() - t0
                return out
            except (ConfigError, KeyError, TypeError, ValueError):
                pass  # stale or corrupt: recompute
        out = compute()
        save_artifact(path, kind, dump(out), key)
        self.timings[kind] = time.perf_counter() - t0
        return out

    # --- stages ------------------------------------------------------------------------------
    @cached_property
    def model(self):
        from .model.robot import BipedModel
        return BipedModel(self.cfg.robot)

    def optimise_library(self, seed: int | None = None):
        from .gaits import optimise_gaits
        gcfg = self.cfg.gaits if seed is None else dataclasses.replace(self.cfg.gaits, seed=seed)
        t0 = time.perf_counter()
        lib = optimise_gaits(self.model, gcfg, self.progress)
        self.timings["gaits"] = time.perf_counter() - t0
        return lib

    @cached_property
    def library(self):
        from .gaits import GaitLibrary, load_library
        from .gaits.optimize import GaitOptConfig
        t0 = time.perf_counter()
        if self.library_path:
            lib = load_library(self.library_path)
        elif self.cfg.robot == RobotParams() and self.cfg.gaits == GaitOptConfig():
            lib = load_library()
        else:
            from . import __version__
            from .gaits import initial_guess
            tpl, z0, beta0 = initial_guess()
            key = {"driftless": __version__, "stage_version": STAGE_VERSION, "robot": self.cfg.robot.to_dict(),
                   "gaits": _asdict(self.cfg.gaits), "start": [tpl.to_dict(), z0.tolist(), beta0]}
            path = self.cache / f"gait_library-{content_hash(key)}.json"
            try:
                lib = GaitLibrary.load(path)
            except ConfigError:  # not there, stale or corrupt: optimise
                lib = self.optimise_library()
                lib.save(path)
        if lib.robot != self.cfg.robot:
            raise ConfigError("the gait library was made for other robot parameters than --robot gives",
                              "library")
        self.timings.setdefault("gaits", time.perf_counter() - t0)
        return lib

    @cached_property
    def stride_maps(self):
        return self.library.stride_maps(self.model, self.cfg.reduced.steps_per_step)

    def exact(self, p: int, Z):
        """WAF (17): the exact reduced map for primitive p at states Z."""
        return self.stride_maps[p].batch(Z)

    def _key(self, *extra) -> dict:
        from . import __version__
        k = {"driftless": __version__, "stage_version": STAGE_VERSION, "library": self.library.config(),
             "reduced": _asdict(self.cfg.reduced)}
        for name in extra:
            k[name] = _asdict(getattr(self.cfg, name))
        return k

    @cached_property
    def certificate(self):
        from .stability import Certificate, certify
        lib = self.library

        def compute():
            maps = [(lambda Z, p=p: self.exact(p, Z).z_next) for p in range(len(lib.names))]
            zs = list(self.fixed_points)
            Js = [sm.jacobian(z) for sm, z in zip(self.stride_maps, zs)]
            return certify(maps, zs, Js, self.cfg.certificate)
        return self._cached("certificate", self._key("certificate"), compute,
                            lambda c: c.to_dict(), Certificate.from_dict)

    @cached_property
    def fixed_points(self) -> np.ndarray:
        return np.array([sm.fixed_point(z) for sm, z in zip(self.stride_maps, self.library.fixed_points)])

    @cached_property
    def awaf_info(self) -> dict:
        """The AWAF artifact: fits, mesh nodes dropped because the robot falls there, M-bar check."""
        from .arcs.box import Box
        from .arcs.fit import fit_awaf
        from .arcs.mesh import Mesh, sample_mesh
        cert, fc, names = self.certificate, self.cfg.fit, tuple(self.library.names)

        def compute():
            self._check_mbar_feasible(cert)
            box = Box(tuple(self.fixed_points.mean(axis=0)), max(cert.R, fc.R))
            mesh = Mesh(box, fc.mesh_n)
            values = sample_mesh(self.exact, mesh, names, self.progress, fc.workers)
            falls = {n: int(np.sum(~v.ok)) for n, v in zip(names, values.nodes)}
            if fc.infeasible == "error" and any(falls.values()):
                raise DriftlessError(f"the robot falls at mesh nodes of B_R (per primitive: {falls}); shrink "
                                     "R or set [fit] infeasible = \"drop\"")
            keep_n, keep_c = self._near_mbar(cert, mesh.nodes, mesh), self._near_mbar(cert, mesh.check, mesh)
            values = dataclasses.replace(values, nodes=tuple(_mask(v, keep_n) for v in values.nodes),
                                         check=tuple(_mask(v, keep_c) for v in values.check))
            return {"awaf": fit_awaf(values, fc).to_dict(), "falls_at_nodes": falls,
                    "nodes_in_fit": {n: int(np.sum(v.ok)) for n, v in zip(names, values.nodes)},
                    "mesh_nodes": fc.mesh_n ** 2}
        return self._cached("awaf", self._key("certificate", "fit"), compute, lambda d: d, lambda d: d)

    @cached_property
    def awaf(self):
        from .arcs import AWAF
        return AWAF.from_dict(self.awaf_info["awaf"])

    @staticmethod
    def _near_mbar(cert, Z, mesh) -> np.ndarray:
        """Points of the mesh within one mesh spacing of M-bar(kappa): Theorem 1 confines the
        reduced state to M-bar, so the fit needs (and gets) accuracy there (paper, Section IV-C)."""
        h = 2 * mesh.box.radius / (mesh.n - 1)
        offs = h * np.array([[a, b] for a in (-1, 0, 1) for b in (-1, 0, 1)])
        return np.any([cert.in_Mbar(Z + o) for o in offs], axis=0)

    def _check_mbar_feasible(self, cert, n: int = 90):
        """The trapping set M-bar(kappa) must lie where every rho_p is defined (the mesh may drop
        nodes of B_R outside it, never inside)."""
        pts = [cert.boundary(p, "M", n) for p in range(len(cert.primitives))] + [self.fixed_points]
        Z = np.vstack(pts)
        for p, name in enumerate(self.library.names):
            ok = self.exact(p, Z).ok
            if not ok.all():
                z = Z[np.flatnonzero(~ok)[0]]
                raise DriftlessError(f"{name}: the robot falls at z = ({z[0]:.5g}, {z[1]:.5g}) inside the "
                                     f"trapping set M-bar(kappa = {cert.kappa:g}); choose a smaller kappa")

    @cached_property
    def nwa(self):
        from .arcs import NWA
        return NWA.from_exact(self.exact, self.fixed_points, tuple(self.library.names))

    @cached_property
    def waf(self):
        from .arcs import WAF
        return WAF(self.exact, tuple(self.library.names))

    def with_fit(self, fit) -> "Pipeline":
        """The same pipeline with other AWAF fit settings (shares the cache)."""
        cfg = RunConfig({**self.cfg.sections, "fit": fit})
        other = Pipeline(cfg, self.library_path, self.cache, self.progress)
        for name in ("library", "model", "stride_maps", "certificate", "fixed_points"):
            if name in self.__dict__:
                other.__dict__[name] = self.__dict__[name]
        return other

    def actions(self, name: str):
        if name not in ("nwa", "waf", "awaf"):
            raise ConfigError(f"actions: expected nwa, waf or awaf, got {name!r}", "actions", name)
        return getattr(self, name)

    @property
    def dwell(self) -> int:
        return int(self.certificate.N_d)

    def drift(self, sequences=None, length=None, seed=None):
        from .experiments.drift import drift_study
        d = self.cfg.drift
        n = d.sequences if sequences is None else sequences
        L = d.length if length is None else length
        s = d.seed if seed is None else seed
        if n < 1 or L < 1:
            raise ConfigError(f"drift: --sequences and --length must be >= 1, got {n} and {L}", "drift")
        if s < 0:
            raise ConfigError(f"drift: --seed must be >= 0, got {s}", "seed", s)
        awaf, nwa = self.awaf, self.nwa
        t0 = time.perf_counter()
        res = drift_study(self.exact, nwa, awaf, self.fixed_points[0], n, L, s, self.dwell,
                          len(self.library.names))
        self.timings["drift"] = time.perf_counter() - t0
        return res

    @cached_property
    def sway_margin(self) -> float:
        """Largest distance of the CoM from the chord of its stride (lateral sway), over the
        primitives' orbits on the full-order model. The planner checks straight segments between
        stride endpoints (Section V-B); inflating the obstacles by this much more keeps the
        executed, swaying CoM path clear as well."""
        from .control.full_order import FullOrderModel
        ec = self.cfg.execute
        fo = FullOrderModel(self.model, ec.kp, ec.kd, ec.friction, ec.rtol, ec.atol, n_samples=25)
        worst = 0.0
        for g, z in zip(self.library.gaits, self.fixed_points):
            o = fo.stride(g, fo.initial_state(g, z))
            a, b = o.com_start[:2], o.com_end[:2]
            d = (b - a) / np.linalg.norm(b - a)
            for frame, rec in o.records:
                for q in rec.q:
                    c = frame.point(self.model.com(q))[:2] - a
                    worst = max(worst, abs(d[0] * c[1] - d[1] * c[0]))
        return float(worst)

    def planning_environment(self, env):
        """``env`` with its obstacles inflated by the robot radius plus the CoM sway."""
        try:
            return dataclasses.replace(env, robot_radius=env.robot_radius + self.sway_margin)
        except ConfigError as exc:
            raise ConfigError(f"{env.name}: with the obstacles inflated by robot_radius + the CoM sway of the "
                              f"gaits ({env.robot_radius} + {self.sway_margin:.3f} m): {exc}", exc.field,
                              exc.value) from None

    def plan(self, env, actions="awaf", seed=None, max_iter=None, goal_bias=None):
        from .planning.rrt import plan as rrt_plan
        pc = self.cfg.planner
        cfg = dataclasses.replace(pc, seed=pc.seed if seed is None else seed,
                                  max_iter=pc.max_iter if max_iter is None else max_iter,
                                  goal_bias=pc.goal_bias if goal_bias is None else goal_bias,
                                  dwell=max(pc.dwell, self.dwell))
        model = self.actions(actions)
        penv = self.planning_environment(env)
        t0 = time.perf_counter()
        out = rrt_plan(penv, model, self.fixed_points[0], cfg)
        self.timings[f"plan_{actions}"] = time.perf_counter() - t0
        return out

    def execute(self, plan, env=None, mode: str = "full"):
        from .experiments.execute import execute_plan
        t0 = time.perf_counter()
        out = execute_plan(self, plan, env, mode)
        self.timings[f"execute_{mode}_{plan.action}"] = time.perf_counter() - t0
        return out
