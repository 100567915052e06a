"""The gait library artifact: a shared base gait and primitives that differ only in beta_p.

As in the paper (Section II, IV-A) all primitives share h_d, theta+ and theta-, so S cap Z is
common and switching at the start of a stride is hybrid invariant through h_c.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..artifacts import content_hash, load_artifact, save_artifact
from ..control.gait import GaitParams
from ..control.stride_map import StrideMap
from ..errors import ConfigError
from ..model.params import RobotParams
from ..model.robot import BipedModel
from .primitive import PrimitiveReport, evaluate_primitive

KIND = "gait_library"


@dataclass(frozen=True)
class GaitLibrary:
    base: GaitParams  # beta ignored
    names: tuple[str, ...]
    betas: tuple[float, ...]
    reports: tuple[PrimitiveReport, ...]
    robot: RobotParams = field(default_factory=RobotParams)
    steps_per_step: int = 40
    provenance: dict = field(default_factory=dict)  # optimiser settings and result summary

    @property
    def robot_hash(self) -> str:
        """Content hash of the robot parameters the library was made for."""
        return content_hash(self.robot.to_dict())

    def gait(self, p: int) -> GaitParams:
        """The gait of primitive p (the base gait with its beta)."""
        return self.base.with_beta(self.betas[p], self.names[p])

    @property
    def gaits(self) -> list[GaitParams]:
        """The gaits of every primitive, in order."""
        return [self.gait(p) for p in range(len(self.names))]

    @property
    def fixed_points(self) -> np.ndarray:
        """z*_p of every primitive, (P, 2) in rad/s."""
        return np.array([r.z_star for r in self.reports])

    def stride_maps(self, model: BipedModel | None = None, steps_per_step: int | None = None,
                    method: str = "rk4"):
        """The primitives' StrideMaps.

        Args:
            model: the robot (default: the library's).
            steps_per_step: fixed steps per step (default: the library's grid, with RK4).
            method: the integrator ("rk4" or "rk8").
        Returns:
            list of StrideMap.
        """
        model = model or BipedModel(self.robot)
        n = steps_per_step or self.steps_per_step
        return [StrideMap(model, g, n, method=method) for g in self.gaits]

    def config(self) -> dict:
        """What the library is (robot, base gait, names, betas, grid): the key of the stages after it."""
        return {"robot": self.robot.to_dict(), "robot_hash": self.robot_hash, "base": self.base.to_dict(), "names": list(self.names),
                "betas": list(self.betas), "steps_per_step": self.steps_per_step}

    def save(self, path: str | Path, make_parents: bool = False) -> Path:
        """Write the library artifact atomically.

        Args:
            path: the output file.
            make_parents: create missing folders (the cache).
        Returns:
            The path written.
        """
        payload = {"primitives": [r.to_dict() | {"beta": b} for r, b in zip(self.reports, self.betas)],
                   "provenance": self.provenance}
        return save_artifact(path, KIND, payload, self.config(), make_parents)

    @classmethod
    def load(cls, path: str | Path) -> "GaitLibrary":
        """The library of an artifact file: its payload checked against its recorded hash and its
        config (``check``).

        Raises:
            ConfigError: an edited, damaged or inconsistent file, naming it.
        """
        doc = load_artifact(path, KIND, verify=True)
        cfg, pl = doc["config"], doc["payload"]
        try:
            reps = tuple(PrimitiveReport(**{k: v for k, v in p.items() if k != "beta"})
                         for p in pl["primitives"])
            lib = cls(GaitParams.from_dict(cfg["base"]), tuple(cfg["names"]), tuple(cfg["betas"]), reps,
                      RobotParams.from_dict(cfg["robot"]), int(cfg["steps_per_step"]), pl.get("provenance", {}))
            betas = [p["beta"] for p in pl["primitives"]]
        except (KeyError, TypeError, AttributeError) as exc:
            raise ConfigError(f"{path}: malformed gait library ({exc})", str(path)) from None
        try:
            lib.check(betas)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}", str(path)) from None
        return lib

    def check(self, payload_betas=None):
        """The payload agrees with the config: at least one primitive, one report per name (in
        order, with its beta), a robot hash that is the robot's, and finite, physical metrics.

        Args:
            payload_betas: the betas recorded beside the reports (None: not checked).
        Raises:
            ConfigError: what disagrees.
        """
        if not self.names:
            raise ConfigError("the gait library has no primitives", "names")
        if len(self.betas) != len(self.names) or len(set(self.names)) != len(self.names):
            raise ConfigError(f"the library's names {list(self.names)} and betas {list(self.betas)} do not pair up",
                              "names")
        if [r.name for r in self.reports] != list(self.names):
            raise ConfigError(f"the library lists primitives {list(self.names)} but reports "
                              f"{[r.name for r in self.reports]}", "primitives")
        if payload_betas is not None and [float(b) for b in payload_betas] != [float(b) for b in self.betas]:
            raise ConfigError("the primitives' betas differ from the library's config", "betas")
        for r in self.reports:
            nums = [r.spectral_radius, r.dq1_deg, r.speed_mps, r.stride_time_s, *r.z_star]
            if not all(np.isfinite(nums)) or not (r.speed_mps > 0 and r.stride_time_s > 0 and abs(r.dq1_deg) <= 180
                                                  and 0 <= r.spectral_radius < 1):
                raise ConfigError(f"primitive {r.name}: its report is not a walking gait's (speed {r.speed_mps}, "
                                  f"stride {r.stride_time_s} s, dq1 {r.dq1_deg} deg, radius {r.spectral_radius})",
                                  r.name)


def shipped_library_path() -> Path:
    """The shipped library's file (data/gait_library.json)."""
    return Path(str(resources.files("driftless") / "data" / "gait_library.json"))


def load_library(path: str | Path | None = None) -> GaitLibrary:
    """The gait library at ``path``, or the one shipped with the package."""
    return GaitLibrary.load(path or shipped_library_path())


def build_library(model: BipedModel, base: GaitParams, names, betas, z0, steps_per_step: int = 40,
                  provenance: dict | None = None) -> GaitLibrary:
    """Evaluate every primitive of a base gait (fixed points, stability, feasibility, metrics)."""
    reps = []
    z = np.asarray(z0, float)
    for name, beta in zip(names, betas):
        rep, _ = evaluate_primitive(model, base.with_beta(beta, name), z, steps_per_step)
        reps.append(rep)
    return GaitLibrary(base.with_beta(0.0, "base"), tuple(names), tuple(float(b) for b in betas),
                       tuple(reps), model.params, steps_per_step, provenance or {})
