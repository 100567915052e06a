"""The run configuration: one typed dataclass of typed sections, loaded from one TOML file.

``RunConfig.load(path, robot)`` reads the tables ``[gaits]``, ``[reduced]``, ``[certificate]``,
``[fit]``, ``[drift]``, ``[planner]``, ``[horizon]``, ``[execute]``, ``[feedback]``, ``[supervisor]``,
``[mujoco]``, ``[recovery]``, ``[robustness]``, ``[push]``, ``[report]`` (each optional) and the robot
parameters,
and checks every value once (``driftless.schema``). Each stage owns its section's defaults
(``GaitOptConfig`` in ``gaits``, ``CertificateConfig`` in ``stability``, ``FitConfig`` in ``arcs``,
``PlannerConfig`` in ``planning``, ``FeedbackConfig`` in ``control.event_feedback``,
``RecoveryConfig`` in ``control.reaction``, ``ExecConfig``
and ``MujocoConfig`` in ``walk``, ``SupervisorConfig`` in ``policy``, ``RobustnessConfig`` and
``PushConfig`` in ``experiments``); the sections of no single stage live here. Command-line options
override a section with ``RunConfig.replace`` (``commands.py``), never by a second route.

The supervisor's ``replan_*`` settings and the event law's settings were once keys of
``[execute]``; a file that still has them there is read with a one-line notice, as if they were
in ``[supervisor]`` and ``[feedback]``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import sys

from .arcs.fit import FitConfig
from .control.event_feedback import FeedbackConfig
from .control.reaction import RecoveryConfig
from .control.zero_dynamics import METHODS
from .errors import ConfigError
from .experiments.push import SEARCHES, PushConfig
from .experiments.robustness import RobustnessConfig
from .gaits.optimize import GaitOptConfig
from .model.params import RobotParams
from .model.urdf import load_robot
from .planning.horizon import HorizonConfig
from .planning.settings import PlannerConfig
from .policy.settings import SupervisorConfig
from .schema import SEED_MAX, Section, bounded, check_choice, read_toml
from .stability.config import CertificateConfig
from .walk.settings import ExecConfig, MujocoConfig

__all__ = ["RunConfig", "ReducedConfig", "DriftConfig", "ExecConfig", "FeedbackConfig", "SupervisorConfig",
           "MujocoConfig", "RecoveryConfig", "RobustnessConfig", "PushConfig", "ReportConfig", "RobotParams", "load_robot"]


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
        check_choice(prefix + "method", self.method, METHODS)


@dataclass(frozen=True)
class DriftConfig(Section):
    """The drift study of Table I: ``sequences`` random sequences of ``length`` strides, ``seed``."""

    sequences: int = bounded(50, 1, 1_000_000)
    length: int = bounded(100, 1, 1_000_000)
    seed: int = bounded(0, 0, SEED_MAX)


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
    ``polar_strides`` strides after the push, searched on [0, ``polar_max_ns``] to ``polar_tol_ns``
    (N s) by ``polar_search``: "bisect", or "scan" (the envelope: every push up to it survived;
    ``experiments.push.survivable_push``).

    ``moving_trials``: trials a point of the moving-obstacles study (0 leaves it out) in
    ``reproduce --moving-env`` (environments/crossing.toml), every mover at each of
    ``moving_speeds`` (m/s), and with its first n movers for n in ``moving_counts``
    (``experiments.moving``).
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
    polar_search: str = "bisect"
    moving_trials: int = bounded(6, 0, 10_000)
    moving_speeds: tuple[float, ...] = bounded((0.2, 0.4, 0.6, 0.8), 0.0, 10.0, lo_open=True)
    moving_counts: tuple[int, ...] = bounded((1, 2, 3), 0, 1000)

    def check(self, prefix: str = ""):
        """Each curve has at least one point.

        Args:
            prefix: prepended to field names in messages.
        """
        for name in ("push_ns", "mass_errors"):
            if not getattr(self, name):
                raise ConfigError(f"{prefix}{name}: expected at least one value, got []", prefix + name, [])
        check_choice(prefix + "polar_search", self.polar_search, SEARCHES)


def _sections() -> dict[str, type]:
    return {"gaits": GaitOptConfig, "reduced": ReducedConfig, "certificate": CertificateConfig,
            "fit": FitConfig, "drift": DriftConfig, "planner": PlannerConfig, "horizon": HorizonConfig,
            "execute": ExecConfig,
            "feedback": FeedbackConfig, "supervisor": SupervisorConfig, "mujoco": MujocoConfig,
            "recovery": RecoveryConfig, "robustness": RobustnessConfig, "push": PushConfig, "report": ReportConfig}


def _moved_keys(data: dict, path, notice) -> dict:
    """``[execute]`` keys that moved to ``[supervisor]`` or ``[feedback]``, moved there (a notice
    each); a key given in both places is an error."""
    execute = data.get("execute")
    if not isinstance(execute, dict):
        return data
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for section, kind in (("supervisor", SupervisorConfig), ("feedback", FeedbackConfig)):
        for key in [k for k in execute if k in {f.name for f in dataclasses.fields(kind)}]:
            target = data.setdefault(section, {})
            if not isinstance(target, dict):
                continue
            if key in target:
                raise ConfigError(f"{path}: {key} is given in [execute] and in [{section}]; keep [{section}] {key}",
                                  f"{section}.{key}")
            target[key] = data["execute"].pop(key)
            notice(f"driftless: {path}: [execute] {key} is now [{section}] {key}; read as such")
    return data


def _stderr(line: str):
    print(line, file=sys.stderr)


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
    horizon: HorizonConfig = field(default_factory=HorizonConfig)
    execute: ExecConfig = field(default_factory=ExecConfig)
    feedback: FeedbackConfig = field(default_factory=FeedbackConfig)
    supervisor: SupervisorConfig = field(default_factory=SupervisorConfig)
    mujoco: MujocoConfig = field(default_factory=MujocoConfig)
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)
    push: PushConfig = field(default_factory=PushConfig)
    report: ReportConfig = field(default_factory=ReportConfig)

    @classmethod
    def load(cls, path: str | Path | None = None, robot: str | Path | None = None, notice=_stderr) -> "RunConfig":
        """The configuration of a TOML file (and robot parameters), every value checked.

        Args:
            path: a TOML file with any of the section tables, or None for the defaults.
            robot: a robot parameter TOML file, or None for the defaults.
            notice: where the one-line notices of moved keys go (default: stderr).
        Returns:
            RunConfig.
        Raises:
            ConfigError: an unknown section, a table that is not a table, or a bad value, naming
                the file, the section, the field and the value.
        """
        data = _moved_keys(read_toml(path), path, notice) if path else {}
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

