"""What a backward push at the step's start needs, and what it costs (the research study behind
docs/push_recovery.md, "Which lever decides"; ``python -m driftless.experiments.push_trade``).

From the shipped optimum, the gait optimisation continues with a larger ``[gaits] min_thetadot``
(the least theta' along a step), for straight walking alone and for the turning pair alone (so
that neither constrains the other); each optimum is pushed at 3 N s in 8 directions x 8 phases.
Then a 3 N s backward push just after an impact with each output's interior Bezier coefficients
shifted by +-0.1 or +-0.2 rad from the push on (what a step-level law could do), and a 2 N s one
against the PD gains: it is the gait, not the law's gains, that decides.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..control.event_feedback import shifted_alpha
from ..errors import DriftlessError, GaitFailure
from ..gaits.library import GaitLibrary, build_library, load_library
from ..gaits.optimize import GaitOptConfig, optimize_parameters, turning_beta
from ..model.robot import BipedModel
from ..walk.push import Push
from ..walk.settings import ExecConfig
from ..walk.spec import WalkerSpec
from .push import PushConfig, push_study

MARGINS = (("straight", ("R1",), (0.0,), 0.45), ("turning", ("R2", "R3"), (45.0, -45.0), 0.42),
           ("turning", ("R2", "R3"), (45.0, -45.0), 0.48))


def _walks_on(walker, gaits, push: Push, strides: int = 3) -> bool:
    """Whether ``strides`` strides stay up: the first of ``gaits[-1]``, pushed, then of gaits[0]."""
    try:
        for k in range(strides):
            walker.stride(gaits[-1] if k == 0 else gaits[0], push if k == 0 else None)
    except GaitFailure:
        return False
    return True


def push_trade(lib: GaitLibrary, loop: ExecConfig, margins=MARGINS, progress: bool = False) -> dict:
    """The trade between the theta' margin, turning and the lateral CoP (module docstring).

    Args:
        lib: the shipped library (the start point); loop: the closed loop's settings;
        margins: (tag, names, turn targets, min_thetadot) of each re-optimisation;
        progress: show the optimiser's progress.
    Returns:
        dict of one line per measurement.
    """
    model = BipedModel(lib.robot)
    spec = WalkerSpec(lib.robot, loop, samples=0)
    push3 = PushConfig("R1", 3.0)
    out = {}
    for tag, names, turns, margin in margins:
        cfg = dataclasses.replace(GaitOptConfig(), names=names, turn_deg=turns, min_thetadot=margin, max_cop_m=0.2,
                                  cop_weight=5.0, turn_weight=30.0, rounds=(6,)).for_robot(model.params)
        key = f"{tag}_min_thetadot_{margin}"
        try:
            base, betas, zs, _ = optimize_parameters(model, lib.base, cfg, lib.fixed_points[0],
                                                     turning_beta(lib.betas, 0.1), progress)
        except DriftlessError as exc:
            out[key] = f"infeasible: {exc}"
            continue
        new = build_library(model, base, names, betas, zs[0], cfg.steps_per_step)
        rep = new.reports[0]
        res = push_study(spec, new.gaits[0], new.fixed_points[0], dataclasses.replace(push3, primitive=names[0]),
                         progress=False)
        out[key] = (f"turn {rep.dq1_deg:+.1f} deg, speed {rep.speed_mps:.3f} m/s, lateral CoP "
                    f"{rep.max_cop_offset_m:.3f} m, falls at 3 N s {res.summary()['falls']} of 64")
    shipped = push_study(spec, lib.gaits[0], lib.fixed_points[0], push3, progress=False)
    r2 = lib.reports[1]
    out["shipped_R1"] = (f"turn of R2 {r2.dq1_deg:+.1f} deg, lateral CoP {r2.max_cop_offset_m:.3f} m, "
                         f"R1 falls at 3 N s {shipped.summary()['falls']} of 64")
    walker, g, z = WalkerSpec(lib.robot, loop).build(), lib.gaits[0], lib.fixed_points[0]
    rescued = 0
    for j in range(7):  # each output's interior coefficients shifted from the push (at the step's start) on
        for shift in (-0.2, -0.1, 0.1, 0.2):
            pushed = dataclasses.replace(g, alpha=shifted_alpha(g.alpha, np.eye(7)[j] * shift))
            walker.reset(g, z)
            rescued += _walks_on(walker, [g, pushed], Push(0, 0.0, (-3.0, 0.0)))
    out["bump_rescues_of_28"] = rescued
    for kp, kd in ((25.0, 10.0), (100.0, 20.0), (400.0, 40.0), (1600.0, 80.0)):
        w = WalkerSpec(lib.robot, dataclasses.replace(loop, kp=kp, kd=kd)).build()
        w.reset(g, z)
        out[f"backward_2ns_kp{kp:g}_kd{kd:g}"] = "walks on" if _walks_on(w, [g], Push(0, 0.0, (-2.0, 0.0))) else "falls"
    return out


if __name__ == "__main__":
    print(json.dumps(push_trade(load_library(), ExecConfig(), progress=True), indent=1))
