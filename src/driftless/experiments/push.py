"""The push test: a horizontal impulse on the pelvis at K phases of a step and in D directions,
then 10 strides of the same primitive, on the full-order closed loop (``control.full_order.Push``).

Directions are measured in the world from the robot's heading at the pushed stride's start
(0 deg: forward, 90 deg: to its left, 180 deg: backward); phases are fractions k / K of the first
step's theta range (0: just after the impact). Each trial starts on the primitive's orbit (its
fixed point z*) and is one task of the sweep engine, so trials run anywhere with the same result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, GaitFailure

RECOVERED_TOL = 1e-3  # |z - z*| (rad/s) below which a pushed robot counts as back on its orbit


@dataclass(frozen=True)
class PushTrial:
    """One pushed walk: where and how hard, whether it fell (and how), the change of z over the
    pushed stride, and the strides until |z - z*| < RECOVERED_TOL (None: not within the walk)."""

    direction_deg: float
    phase: float
    impulse_ns: float
    fell: bool
    failure: str
    dz: float
    recovered: int | None


@dataclass(frozen=True)
class PushResult:
    """A push study of one primitive."""

    primitive: str
    impulse_ns: float
    strides: int
    trials: tuple[PushTrial, ...]

    def summary(self) -> dict:
        """``{"trials", "falls", "worst_dz", "recovered_strides"}`` and the study's settings:
        worst_dz is the largest |z - z*| after the pushed stride among the walks that did not
        fall (rad/s); recovered_strides the mean number of strides until |z - z*| < 1e-3 among
        them (a walk that never gets there counts as its length, and is counted in
        ``not_recovered``)."""
        up = [t for t in self.trials if not t.fell]
        rec = [self.strides if t.recovered is None else t.recovered for t in up]
        return {"primitive": self.primitive, "impulse_ns": self.impulse_ns, "trials": len(self.trials),
                "falls": len(self.trials) - len(up), "worst_dz": max((t.dz for t in up), default=None),
                "recovered_strides": float(np.mean(rec)) if rec else None,
                "not_recovered": sum(t.recovered is None for t in up)}


def _check_counts(phases, directions, strides):
    """K, D and the strides walked after a push are integers in range, else a ConfigError naming them."""
    for name, v, lo, hi in (("phases", phases, 1, 360), ("directions", directions, 1, 360), ("strides", strides, 1, 1000)):
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ConfigError(f"{name}: expected an integer in {lo}..{hi}, got {v!r}", name, v)


def _push_task(robot, gait, exec_config, z_star, feedback, direction_deg: float, phase: float, impulse_ns: float,
               strides: int) -> PushTrial:
    """One trial (a sweep task): plain parameters in, the full-order model built per worker."""
    from ..artifacts import content_hash
    from ..control.full_order import FullOrderModel, Push
    from ..model.robot import BipedModel
    from ..sweep import memo
    model = memo(("model", content_hash(robot.to_dict())), lambda: BipedModel(robot))
    fo = memo(("full_order", content_hash(robot.to_dict()), repr(exec_config), repr(feedback)),
              lambda: FullOrderModel.from_config(model, exec_config, 0, feedback=feedback))
    a = math.radians(direction_deg)
    push = Push(0, phase, (impulse_ns * math.cos(a), impulse_ns * math.sin(a)))
    z_star = np.asarray(z_star, float)
    state = fo.initial_state(gait, z_star)
    dz, recovered = 0.0, None
    try:
        for k in range(strides + 1):
            out = fo.stride(gait, state, push if k == 0 else None)
            state = out.state
            err = float(np.linalg.norm(out.z_next - z_star))
            if k == 0:
                dz = err
            if recovered is None and err < RECOVERED_TOL:
                recovered = k + 1
    except GaitFailure as exc:
        return PushTrial(direction_deg, phase, impulse_ns, True, str(exc), dz, None)
    return PushTrial(direction_deg, phase, impulse_ns, False, "", dz, recovered)


def push_study(robot, gait, exec_config, z_star, primitive: str, impulse_ns: float, phases: int = 8,
               directions: int = 8, strides: int = 10, engine=None, progress: bool = True,
               feedback=None) -> PushResult:
    """Push primitive ``gait`` at ``phases`` phases and in ``directions`` directions.

    Args:
        robot: the RobotParams.
        gait: the primitive's GaitParams.
        exec_config: the ``ExecConfig`` of the closed loop (gains, tolerances, touchdown rule).
        z_star: the primitive's fixed point (rad/s).
        primitive: its name.
        impulse_ns: the impulse (N s, >= 0).
        phases, directions: K and D (>= 1 each).
        strides: strides walked after the pushed one.
        engine: where the trials run (``sweep.Engine``; default: this process).
        progress: show a progress bar.
        feedback: the event-based stride law (``control.event_feedback``) when
            ``exec_config.event_feedback`` is on.
    Returns:
        PushResult.
    Raises:
        ConfigError: a bad count or impulse.
    """
    from ..sweep import Engine
    _check_counts(phases, directions, strides)
    if isinstance(impulse_ns, bool) or not isinstance(impulse_ns, (int, float)) or not 0 <= impulse_ns <= 1000 \
            or not math.isfinite(impulse_ns):
        raise ConfigError(f"impulse_ns: expected a number of N s in 0..1000, got {impulse_ns!r}", "impulse_ns",
                          impulse_ns)
    tasks = [(360.0 * d / directions, k / phases) for d in range(directions) for k in range(phases)]
    trials = (engine or Engine()).map(_push_task, [(d, ph, float(impulse_ns), strides) for d, ph in tasks],
                                      shared=(robot, gait, exec_config, tuple(map(float, z_star)), feedback),
                                      desc=f"push {primitive}", progress=progress, unit="trial")
    return PushResult(primitive, float(impulse_ns), strides, tuple(trials))


@dataclass(frozen=True)
class SurvivablePush:
    """The largest push a primitive survives, by direction: in each direction, the largest impulse
    (to ``tol``) at which none of the ``phases`` pushed walks falls, by bisection on [0, max_ns]
    (the search assumes that a walk which survives an impulse survives every smaller one in that
    direction; ``max_ns`` itself survived reads as "at least max_ns")."""

    primitive: str
    directions_deg: tuple[float, ...]
    survivable_ns: tuple[float, ...]
    phases: int
    strides: int
    max_ns: float
    tol: float


def survivable_push(robot, gait, exec_config, z_star, primitive: str, directions: int = 8, phases: int = 4,
                    strides: int = 3, max_ns: float = 10.0, tol: float = 0.25, engine=None, progress: bool = True,
                    feedback=None) -> SurvivablePush:
    """The largest survivable push of one primitive in each of ``directions`` directions (the
    report's polar plot): bisection on the impulse, all directions' trials of a round as one sweep.

    Args:
        robot, gait, exec_config, z_star, primitive, feedback: as for ``push_study``.
        directions: D directions, 360 k / D deg from the heading (>= 1).
        phases: K phases of the first step, k / K (>= 1).
        strides: strides walked after the pushed one (a fall after a push shows within two).
        max_ns: the top of the search (N s, > 0).
        tol: the search's resolution (N s, > 0).
        engine, progress: where the trials run; a progress bar.
    Returns:
        SurvivablePush.
    Raises:
        ConfigError: a bad count or bound.
    """
    from ..sweep import Engine
    _check_counts(phases, directions, strides)
    for name, v in (("max_ns", max_ns), ("tol", tol)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 < v <= 1000:
            raise ConfigError(f"{name}: expected a number of N s in (0, 1000], got {v!r}", name, v)
    engine = engine or Engine()
    dirs = [360.0 * d / directions for d in range(directions)]
    lo, hi = [0.0] * directions, [float(max_ns)] * directions
    probe = list(hi)  # first round: does the top survive?
    shared = (robot, gait, exec_config, tuple(map(float, z_star)), feedback)
    active, r = list(range(directions)), 0
    while active:
        r += 1
        tasks = [(dirs[d], k / phases, probe[d], strides) for d in active for k in range(phases)]
        trials = engine.map(_push_task, tasks, shared=shared, desc=f"survivable push {primitive} (round {r})",
                            progress=progress, unit="trial")
        for i, d in enumerate(active):
            if any(t.fell for t in trials[i * phases:(i + 1) * phases]):
                hi[d] = probe[d]
            else:
                lo[d] = probe[d]
        active = [d for d in active if hi[d] - lo[d] > tol]
        probe = [(a + b) / 2 for a, b in zip(lo, hi)]
    return SurvivablePush(primitive, tuple(dirs), tuple(lo), phases, strides, float(max_ns), float(tol))
