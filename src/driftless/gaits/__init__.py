"""Gait primitives: the optimised library of R1 (straight), R2/R3 (turn left/right) (DESIGN §5)."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np

from ..config import dataclass_dict
from ..control.gait import GaitParams
from ..model.robot import BipedModel
from .library import GaitLibrary, build_library, load_library, shipped_library_path
from .optimize import GaitOptConfig, optimise_library

__all__ = ["GaitLibrary", "GaitOptConfig", "build_library", "load_library", "optimise_gaits",
           "shipped_library_path", "initial_guess"]


def initial_guess() -> tuple[GaitParams, np.ndarray, float]:
    """The optimiser's starting point shipped with the package: (base gait, z0, beta0)."""
    d = json.loads((resources.files("driftless") / "data" / "initial_gait.json").read_text())
    return GaitParams.from_dict(d), np.array(d["z0"]), float(d["beta"])


def optimise_gaits(model: BipedModel, cfg: GaitOptConfig, progress: bool = True) -> GaitLibrary:
    """Optimise the shared base gait and the beta_p, then evaluate every primitive."""
    template, z0, beta0 = initial_guess()
    base, betas, zs, history = optimise_library(model, template, cfg, z0, beta0, progress)
    prov = {"optimiser": "SLSQP in a re-centred box", "config": dataclass_dict(cfg), "history": history}
    return build_library(model, base, cfg.names, betas, zs[0], cfg.steps_per_step, prov)
