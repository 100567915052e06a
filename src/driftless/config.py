"""The run configuration: one typed dataclass of typed sections, loaded from one TOML file.

``RunConfig.load(path, robot)`` reads the tables ``[gaits]``, ``[reduced]``, ``[certificate]``,
``[fit]``, ``[drift]``, ``[planner]``, ``[execute]``, ``[report]`` (each optional) and the robot parameters, and
checks every value once (``driftless.schema``). Each stage owns its section's defaults
(``GaitOptConfig`` in ``gaits``, ``CertificateConfig`` in ``stability``, ``FitConfig`` in ``arcs``,
``PlannerConfig`` in ``planning``); the sections of no single stage live here. Command-line
options override a section with ``RunConfig.replace`` (``commands.py``), never by a second route.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from .arcs.fit import FitConfig
from .errors import ConfigError
from .gaits.optimize import GaitOptConfig
from .model.params import RobotParams, load_robot
from .planning.rrt import PlannerConfig
from .schema import SEED_MAX, Section, bounded, read_toml
from .stability.config import CertificateConfig

__all__ = ["RunConfig", "ReducedConfig", "DriftConfig", "ExecConfig", "ReportConfig", "RobotParams", "load_robot"]


@dataclass(frozen=True)
class ReducedConfig(Section):
    """The reduced stride map (14)-(15): ``steps_per_step`` fixed steps in theta per step of
    ``method``: "rk8" (the 8th-order method of DOP853; the default, 12 steps: error 8e-10 in z
    against 640 RK4 steps) or "rk4" (the gait optimiser's, 40 steps: error 3e-7)."""

    steps_per_step: int = bounded(12, 4, 2000)
    method: str = "rk8"

    def check(self, prefix: str = ""):
        """The method is known.

        Args:
            prefix: prepended to field names in messages.
        """
        from .control.zero_dynamics import METHODS
        if self.method not in METHODS:
            raise ConfigError(f"{prefix}method: expected one of {tuple(METHODS)}, got {self.method!r}",
                              prefix + "method", self.method)


@dataclass(frozen=True)
class DriftConfig(Section):
    """The drift study of Table I: ``sequences`` random sequences of ``length`` strides, ``seed``."""

    sequences: int = bounded(50, 1, 1_000_000)
    length: int = bounded(100, 1, 1_000_000)
    seed: int = bounded(0, 0, SEED_MAX)


@dataclass(frozen=True)
class ExecConfig(Section):
    """Full-order execution: PD gains on the outputs (kp in 1/s^2, kd in 1/s), integrator
    tolerances (DOP853; the defaults give a stride within 6e-11 in z of an rtol 1e-12 run), the
    friction coefficient mu_s, the CoM samples per phase for paths, and the least progress in
    theta (fraction of the step) at which a swing-toe touchdown is an impact (a shorter step), not
    a fall. The replanning supervisor (``experiments.robustness``) replans after a stride whose
    measured CoM, heading or z is farther than replan_position_m, replan_heading_rad or replan_z
    from the plan's prediction; its plans keep replan_position_m + replan_clearance_m farther from
    obstacles than the nominal plan (the deviation it tolerates, plus what a disturbance adds
    within one stride, before the next replan can act); its RRT searches draw the goal with
    probability replan_goal_bias (the first plan keeps ``[planner] goal_bias``, the paper's plain
    RRT by default), for at most replan_max_iter iterations each, restarted with the next seed,
    replan_restarts x replan_max_iter iterations in all: a replan has a walk waiting on it.
    event_feedback turns on the event-based stride law (``control.event_feedback``, LQR with
    R = feedback_r I, bumps clipped to feedback_max_rad); off by default, so that executions run
    the library's primitives as the paper does."""

    kp: float = bounded(100.0, 0.0, 1e4)
    kd: float = bounded(20.0, 0.0, 1e3)
    rtol: float = bounded(5e-10, 1e-13, 1e-3)
    atol: float = bounded(5e-11, 1e-14, 1e-3)
    friction: float = bounded(0.7, 0.0, 2.0, lo_open=True)
    samples_per_phase: int = bounded(8, 1, 1000)
    min_touchdown_progress: float = bounded(0.5, 0.0, 1.0)  # a touchdown before this fraction of the step is a fall
    replan_position_m: float = bounded(0.05, 0.0, 100.0, lo_open=True)  # supervisor: CoM off its prediction
    replan_heading_rad: float = bounded(0.05, 0.0, 10.0, lo_open=True)  # supervisor: heading off its prediction
    replan_z: float = bounded(0.02, 0.0, 10.0, lo_open=True)  # supervisor: |z - predicted z| (rad/s)
    replan_clearance_m: float = bounded(0.0, 0.0, 100.0)  # supervisor's plans: extra room beyond replan_position_m
    replan_goal_bias: float = bounded(0.1, 0.0, 1.0, hi_open=True)  # the supervisor's RRT searches' goal bias
    replan_max_iter: int = bounded(250, 1, 10_000_000)  # iterations of one replan search (at most [planner] max_iter)
    replan_restarts: int = bounded(3, 1, 1000)  # a replan's searches run at most this many x replan_max_iter iterations
    event_feedback: bool = False  # event-based stride law (control.event_feedback), off: the paper's primitives
    feedback_r: float = bounded(0.1, 0.0, 1e6, lo_open=True)  # LQR: R = feedback_r I against Q = I
    feedback_max_rad: float = bounded(0.1, 0.0, 1.0, lo_open=True)  # clip of each bump (rad)


@dataclass(frozen=True)
class ReportConfig(Section):
    """The robustness curves of ``reproduce``'s report (``experiments.robustness.robustness_curves``):
    ``trials`` trials per point and policy (0 leaves the curves out), seeded by ``seed``.

    Reach rate against the push impulse: ``push_ns`` (N s) every ``push_every`` strides, on plants
    of ``push_mass_error`` / ``push_length_error`` (fractions). Reach rate against the model error:
    mass error F in ``mass_errors`` with length error ``length_per_mass`` * F, no pushes.

    ``drawn_push_ns``: the push of the one replanned walk drawn (trial 0 of that point, every
    ``push_every`` strides, on the plants of the push curve).

    ``mujoco``: the MuJoCo section (R1 for ``mujoco_strides`` strides against z*_1 and the rigid
    impact map; the plan open loop and replanned in MuJoCo; ``experiments.mujoco_execute``).

    ``polar_directions``: the polar plot of the largest push each primitive survives in each of
    that many directions (0 leaves it out), at ``polar_phases`` phases of a step, walking
    ``polar_strides`` strides after the push, searched by bisection on [0, ``polar_max_ns``] to
    ``polar_tol_ns`` (N s; ``experiments.push.survivable_push``).
    """

    trials: int = bounded(2, 0, 10_000)
    seed: int = bounded(0, 0, SEED_MAX)
    push_ns: tuple[float, ...] = bounded((0.0, 2.0, 4.0, 6.0, 8.0, 10.0), 0.0, 1000.0)
    push_every: int = bounded(8, 1, 1_000_000)
    push_mass_error: float = bounded(0.05, 0.0, 0.5, hi_open=True)
    push_length_error: float = bounded(0.02, 0.0, 0.5, hi_open=True)
    mass_errors: tuple[float, ...] = bounded((0.0, 0.05, 0.10, 0.15), 0.0, 0.5, hi_open=True)
    length_per_mass: float = bounded(0.4, 0.0, 1.0)
    drawn_push_ns: float = bounded(1.0, 0.0, 1000.0)
    mujoco: bool = True
    mujoco_strides: int = bounded(20, 1, 10_000)
    polar_directions: int = bounded(8, 0, 360)
    polar_phases: int = bounded(4, 1, 360)
    polar_strides: int = bounded(3, 1, 1000)
    polar_max_ns: float = bounded(10.0, 0.0, 1000.0, lo_open=True)
    polar_tol_ns: float = bounded(0.5, 0.0, 1000.0, lo_open=True)

    def check(self, prefix: str = ""):
        """Each curve has at least one point.

        Args:
            prefix: prepended to field names in messages.
        """
        for name in ("push_ns", "mass_errors"):
            if not getattr(self, name):
                raise ConfigError(f"{prefix}{name}: expected at least one value, got []", prefix + name, [])


def _sections() -> dict[str, type]:
    return {"gaits": GaitOptConfig, "reduced": ReducedConfig, "certificate": CertificateConfig,
            "fit": FitConfig, "drift": DriftConfig, "planner": PlannerConfig, "execute": ExecConfig,
            "report": ReportConfig}


@dataclass(frozen=True)
class RunConfig:
    """Everything a run may change: the robot and one typed section per stage."""

    robot: RobotParams = field(default_factory=RobotParams)
    gaits: GaitOptConfig = field(default_factory=GaitOptConfig)
    reduced: ReducedConfig = field(default_factory=ReducedConfig)
    certificate: CertificateConfig = field(default_factory=CertificateConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    drift: DriftConfig = field(default_factory=DriftConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    execute: ExecConfig = field(default_factory=ExecConfig)
    report: ReportConfig = field(default_factory=ReportConfig)

    @classmethod
    def load(cls, path: str | Path | None = None, robot: str | Path | None = None) -> "RunConfig":
        """The configuration of a TOML file (and robot parameters), every value checked.

        Args:
            path: a TOML file with any of the section tables, or None for the defaults.
            robot: a robot parameter TOML file, or None for the defaults.
        Returns:
            RunConfig.
        Raises:
            ConfigError: an unknown section, a table that is not a table, or a bad value, naming
                the file, the section, the field and the value.
        """
        data = read_toml(path) if path else {}
        kinds = _sections()
        unknown = set(data) - set(kinds)
        if unknown:
            raise ConfigError(f"{path}: unknown section(s) {sorted(unknown)} (known: {sorted(kinds)})",
                              sorted(unknown)[0])
        secs = {}
        for name, kind in kinds.items():
            table = data.get(name, {})
            if not isinstance(table, dict):
                raise ConfigError(f"{path}: [{name}] must be a table", name)
            try:
                secs[name] = kind.from_dict(table, f"{name}.")
            except ConfigError as exc:
                raise ConfigError(f"{path}: {exc}", exc.field, exc.value) from None
        return cls(robot=load_robot(robot), **secs)

    def replace(self, **changes) -> "RunConfig":
        """A copy with some sections replaced or some fields of a section changed.

        Args:
            changes: ``section=instance`` or ``section={field: value}``; a value of None means
                "keep" (so unset command-line options pass through).
        Returns:
            RunConfig, the changed sections validated (messages name the section).
        """
        new = {}
        for name, value in changes.items():
            current = getattr(self, name)
            if isinstance(value, dict):
                value = {k: v for k, v in value.items() if v is not None}
                if not value:
                    continue
                value = dataclasses.replace(current, **value)
            value.validate(f"{name}.")
            new[name] = value
        return dataclasses.replace(self, **new) if new else self

    def to_dict(self) -> dict:
        """Every section as a table (the run's configuration as TOML would hold it).

        Returns:
            dict of section name to dict.
        """
        return {f.name: getattr(self, f.name).to_dict() for f in dataclasses.fields(self)}

