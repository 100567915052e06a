"""The plan artifact: the RRT's answer, saved and loaded with full validation (Section V-B).

A plan file is the artifact ``{"kind": "plan", ..., "payload": {plan fields, "environment"}}``
written by ``driftless plan --out``. It holds no wall times and no file paths, so planning twice
with the same inputs writes the same bytes. ``load_plan`` checks every field (types, ranges,
lengths, finiteness), the plan against its own environment (start pose, goal reached as claimed)
and, when given, against the gait library it is run with.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..artifacts import load_artifact, save_artifact
from ..errors import ConfigError
from .environment import Environment
from .settings import PlannerConfig

ACTIONS = ("nwa", "waf", "awaf")
KIND = "plan"


@dataclass(frozen=True, eq=False)
class Plan:
    """The planner's answer. When ``found`` is False the path leads to the node closest to the goal.

    poses: (k+1, 3) X [m], Y [m], Theta [rad] of the CoM at the start and after each stride.
    z: (k+1, 2) reduced state (q1', theta') [rad/s] at each node of the path.
    primitives: (k,) primitive index applied on each stride.
    iterations, nodes: RRT iterations used and tree size.
    closest: least distance to the goal reached by any node of the tree (m).
    action: the action model's name (nwa, waf, awaf); env: the environment's name.
    config: the PlannerConfig used; tree_xy: (nodes, 2) CoM position of every tree node (m).
    wall_s: planning time (s); not part of the artifact.
    horizon: the receding-horizon planner's first H strides in a scene with movers
        (``policy.navigator``), not a path to the goal: ``found`` then says the horizon reaches it.
    """

    found: bool
    poses: np.ndarray
    z: np.ndarray
    primitives: np.ndarray
    iterations: int
    nodes: int
    closest: float
    action: str
    env: str
    config: object  # PlannerConfig
    tree_xy: np.ndarray
    wall_s: float = field(default=0.0, compare=False)
    horizon: bool = False

    @property
    def strides(self) -> int:
        """Number of strides k of the path."""
        return len(self.primitives)

    def to_dict(self) -> dict:
        """The plan's fields as JSON-friendly values, without ``wall_s``.

        Returns:
            dict of field name to value.
        """
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("wall_s", "horizon")}
        if self.horizon:  # (a static plan's file is as it always was)
            out["horizon"] = True
        out["config"] = self.config.to_dict()
        for key in ("poses", "z", "primitives", "tree_xy"):
            out[key] = out[key].tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict, where: str = "plan") -> "Plan":
        """A plan from ``to_dict``'s output, every field checked.

        Args:
            data: the dict.
            where: names the source in messages (e.g. the file).
        Returns:
            Plan.
        Raises:
            ConfigError: a missing, mistyped, non-finite, out-of-range or inconsistent field.
        """
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: expected a table of plan fields, got {type(data).__name__}", where)
        names = [f.name for f in dataclasses.fields(cls) if f.name not in ("wall_s", "horizon")]
        missing = [n for n in names if n not in data]
        if missing:
            raise ConfigError(f"{where}: missing plan field(s) {missing}", missing[0])
        found, horizon = data["found"], data.get("horizon", False)
        for name, v in (("found", found), ("horizon", horizon)):
            if not isinstance(v, bool):
                raise ConfigError(f"{where}: {name} must be true or false, got {v!r}", name, v)
        for name in ("iterations", "nodes"):
            v = data[name]
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ConfigError(f"{where}: {name} must be an integer >= 0, got {v!r}", name, v)
        closest = data["closest"]
        if isinstance(closest, bool) or not isinstance(closest, (int, float)) or not math.isfinite(closest) \
                or closest < 0:
            raise ConfigError(f"{where}: closest must be a finite number >= 0, got {closest!r}", "closest", closest)
        if not isinstance(data["action"], str) or not isinstance(data["env"], str):
            raise ConfigError(f"{where}: action and env must be strings", "action")
        if not isinstance(data["config"], dict):
            raise ConfigError(f"{where}: config must be a table, got {data['config']!r}", "config", data["config"])
        try:
            config = PlannerConfig.from_dict(data["config"], "config.")
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}", exc.field, exc.value) from None
        poses = _array(where, "poses", data["poses"], 3)
        z = _array(where, "z", data["z"], 2)
        tree_xy = _array(where, "tree_xy", data["tree_xy"], 2)
        prims = data["primitives"]
        if not isinstance(prims, list) or any(isinstance(p, bool) or not isinstance(p, int) or p < 0
                                              for p in prims):
            raise ConfigError(f"{where}: primitives must be a list of integers >= 0", "primitives")
        primitives = np.array(prims, dtype=np.int64).reshape(-1)
        k = len(primitives)
        if len(poses) != k + 1 or len(z) != k + 1:
            raise ConfigError(f"{where}: {k} primitives need {k + 1} poses and states, got {len(poses)} poses "
                              f"and {len(z)} states", "poses")
        return cls(found, poses, z, primitives, data["iterations"], data["nodes"], float(closest),
                   data["action"], data["env"], config, tree_xy, horizon=horizon)

    def check_against(self, env: Environment, n_primitives: int | None = None, where: str = "plan"):
        """The plan fits its environment (and a library of ``n_primitives`` primitives).

        Args:
            env: the environment the plan claims.
            n_primitives: the number of primitives of the gait library it is run with, or None.
            where: names the source in messages.
        Raises:
            ConfigError: the start pose is not the environment's, ``found`` disagrees with the final
                pose, or a primitive index is not in the library.
        """
        if not np.allclose(self.poses[0], env.start_pose, atol=1e-9):
            raise ConfigError(f"{where}: the plan starts at {self.poses[0].tolist()}, not at the environment's "
                              f"start pose {list(env.start_pose)}", "poses")
        d = float(np.hypot(*(self.poses[-1, :2] - np.array(env.goal))))
        if self.found != (d <= env.tolerance):
            raise ConfigError(f"{where}: found = {str(self.found).lower()}, but the final pose is {d:.4g} m from "
                              f"the goal (tolerance {env.tolerance} m)", "found", self.found)
        if n_primitives is not None and self.strides and int(self.primitives.max()) >= n_primitives:
            raise ConfigError(f"{where}: primitive index {int(self.primitives.max())} is not in the gait "
                              f"library (indices 0..{n_primitives - 1})", "primitives")


def _array(where: str, name: str, value, width: int) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: {name} must be a list of [{width} numbers] rows", name) from None
    if a.size == 0 and name == "tree_xy":
        return a.reshape(0, width)
    if a.ndim != 2 or a.shape[1] != width:
        raise ConfigError(f"{where}: {name} must be a list of [{width} numbers] rows, got shape {a.shape}", name)
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{where}: {name} holds a non-finite value (NaN or inf)", name)
    return a


def save_plan(path: str | Path, plan: Plan, env: Environment, library_config: dict) -> Path:
    """Write the plan artifact (byte-reproducible: no wall time, no path).

    Args:
        path: the output file.
        plan: the plan.
        env: its environment (stored whole, so the file stands alone).
        library_config: the gait library's ``config()``, checked by ``load_plan``.
    Returns:
        The path written.
    """
    return save_artifact(path, KIND, plan.to_dict() | {"environment": env.to_dict()},
                         {"library": library_config, "actions": plan.action})


def load_plan(path: str | Path, library_config: dict | None = None,
              n_primitives: int | None = None) -> tuple[Plan, Environment]:
    """A plan artifact and its environment, fully validated.

    Args:
        path: the plan file written by ``driftless plan --out``.
        library_config: when given, the plan must have been made with this gait library.
        n_primitives: when given, every primitive index must be below it.
    Returns:
        (Plan, Environment).
    Raises:
        ConfigError: one line naming the file and what is wrong.
    """
    art = load_artifact(path, KIND)
    doc, cfg = art.get("payload"), art.get("config")
    if not isinstance(doc, dict) or not isinstance(cfg, dict):
        raise ConfigError(f"{path}: malformed plan artifact (payload and config must be tables)", str(path))
    if "environment" not in doc:
        raise ConfigError(f"{path}: malformed plan artifact (no environment)", str(path))
    try:
        env = Environment.from_dict(doc["environment"])
    except ConfigError as exc:
        raise ConfigError(f"{path}: environment: {exc}", exc.field, exc.value) from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ConfigError(f"{path}: malformed environment in the plan ({exc!r})", str(path)) from None
    plan = Plan.from_dict({k: v for k, v in doc.items() if k != "environment"}, str(path))
    if plan.action not in ACTIONS:
        raise ConfigError(f"{path}: action must be one of {ACTIONS}, got {plan.action!r}", "action", plan.action)
    plan.check_against(env, n_primitives, str(path))
    if library_config is not None and cfg.get("library") != library_config:
        raise ConfigError(f"{path}: the plan was made with another gait library or robot than this run's "
                          "(give the same --library/--robot/--config as for 'plan')", "library")
    return plan, env
