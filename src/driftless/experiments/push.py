"""The push test: a horizontal impulse on the pelvis at K phases of a step and in D directions,
then walks of the same primitive, on a walker (``walk.Push``).

Directions are measured in the world from the robot's heading at the pushed stride's start
(0 deg: forward, 90 deg: to its left, 180 deg: backward); phases are fractions k / K of the first
step's theta range (0: just after the impact). Each trial starts on the primitive's orbit (its
fixed point z*) and is one task of the sweep engine, so trials run anywhere with the same result.
Beside each trial stands the bound of its push (``walk.bound``): the largest impulse in its
direction at its phase with which the gait's zero dynamics still carries the robot over its
stance toe, from the unpushed step on our model (inf for a push with no backward component).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..control.gait import GaitParams
from ..errors import GaitFailure
from ..schema import Section, bounded, check_choice
from ..sweep import Engine
from ..model.chain import THETA_GRAD
from ..walk.bound import StepBound, step_bound
from ..walk.push import Push
from ..walk.spec import WalkerSpec

BOUND_SAMPLES = 400  # samples of the unpushed step the bound is read from
SEARCHES = ("bisect", "scan")  # SurvivableConfig.search

@dataclass(frozen=True)
class PushConfig(Section):
    """``driftless push``: the primitive pushed (by name), the impulse (N s), K phases of the first
    step and D directions, the strides walked after the pushed one, and |z - z*| (rad/s) below which
    a pushed walk counts as back on its orbit."""

    primitive: str = "R1"
    impulse_ns: float = bounded(1.0, 0.0, 1000.0)
    phases: int = bounded(8, 1, 360)
    directions: int = bounded(8, 1, 360)
    strides: int = bounded(10, 1, 1000)
    recovered_tol: float = bounded(1e-3, 0.0, 10.0, lo_open=True)


@dataclass(frozen=True)
class SurvivableConfig(Section):
    """The search for the largest survivable push (the report's polar plot, ``[report] polar_*``):
    D directions, K phases, the strides walked after the push, the top of the search and its
    resolution (N s), and how it searches: "bisect" (on [0, max_ns], which assumes that a walk
    surviving an impulse survives every smaller one) or "scan" (tol, 2 tol, ... up to the first
    fall of each phase: the envelope, every push up to it survived; and the answer per phase)."""

    directions: int = bounded(8, 1, 360)
    phases: int = bounded(4, 1, 360)
    strides: int = bounded(3, 1, 1000)
    max_ns: float = bounded(10.0, 0.0, 1000.0, lo_open=True)
    tol: float = bounded(0.25, 0.0, 1000.0, lo_open=True)
    search: str = "bisect"

    def check(self, prefix: str = ""):
        """The search is known.

        Args:
            prefix: prepended to field names in messages.
        """
        check_choice(prefix + "search", self.search, SEARCHES)


@dataclass(frozen=True)
class PushTrial:
    """One pushed walk: where and how hard, whether it fell (and how), the change of z over the
    pushed stride, and the strides until |z - z*| < ``[push] recovered_tol`` (None: not within the
    walk)."""

    direction_deg: float
    phase: float
    impulse_ns: float
    fell: bool
    failure: str
    dz: float
    recovered: int | None
    bound_ns: float = math.inf


@dataclass(frozen=True)
class PushResult:
    """A push study of one primitive (trials direction by direction, phases within)."""

    primitive: str
    impulse_ns: float
    strides: int
    trials: tuple[PushTrial, ...]
    directions: int = 1

    def summary(self) -> dict:
        """``{"trials", "falls", "worst_dz", "recovered_strides"}`` and the study's settings:
        worst_dz is the largest |z - z*| after the pushed stride among the walks that did not
        fall (rad/s); recovered_strides the mean number of strides until |z - z*| < recovered_tol among
        them (a walk that never gets there counts as its length, and is counted in
        ``not_recovered``)."""
        up = [t for t in self.trials if not t.fell]
        rec = [self.strides if t.recovered is None else t.recovered for t in up]
        per = len(self.trials) // max(self.directions, 1)
        bound = [[None if math.isinf(t.bound_ns) else t.bound_ns for t in self.trials[d * per:(d + 1) * per]]
                 for d in range(self.directions)]
        return {"primitive": self.primitive, "impulse_ns": self.impulse_ns, "trials": len(self.trials),
                "falls": len(self.trials) - len(up), "worst_dz": max((t.dz for t in up), default=None),
                "recovered_strides": float(np.mean(rec)) if rec else None,
                "not_recovered": sum(t.recovered is None for t in up), "bound_ns": bound,
                "above_bound": sum(t.impulse_ns > t.bound_ns for t in self.trials),
                "falls_below_bound": sum(t.fell and t.impulse_ns <= t.bound_ns for t in self.trials)}


def gait_bound(spec: WalkerSpec, gait: GaitParams, z_star) -> StepBound:
    """The zero-dynamics bound along the first step of ``gait``'s stride from z* on our model
    (the controller's robot; ``walk.bound``), through its touchdown into the second step.

    Args:
        spec: the walker (its robot and closed loop; the engine does not matter).
        gait: the primitive; z_star: its fixed point (rad/s).
    Returns:
        StepBound.
    """
    walker = dataclasses.replace(spec, engine="model", plant=None, samples=BOUND_SAMPLES).build()
    walker.reset(gait, np.asarray(z_star, float))
    out = walker.stride(gait)
    frames = []  # the stride's two steps' frames, in order
    for f, _ in out.records:
        if not any(f is g for g in frames):
            frames.append(f)

    def step(frame, after=None):
        recs = [r for f, r in out.records if f is frame]
        return step_bound(walker.plant, np.vstack([r.q for r in recs]), np.vstack([r.qd for r in recs]),
                          frame.mirrored, THETA_GRAD, after)
    return step(frames[0], step(frames[1]))


def pushed_trial(spec: WalkerSpec, gait: GaitParams, z_star, direction_deg: float, phase: float,
                 impulse_ns: float, strides: int, recovered_tol: float) -> PushTrial:
    """One pushed walk (a sweep task): from z*, pushed in the first stride's first step, then
    ``strides`` more strides.

    Args:
        spec: the walker; gait: the primitive; z_star: its fixed point (rad/s);
        direction_deg, phase, impulse_ns: the push; strides: strides after the pushed one;
        recovered_tol: |z - z*| (rad/s) that counts as recovered.
    Returns:
        PushTrial.
    """
    walker = spec.build()
    a = math.radians(direction_deg)
    push = Push(0, phase, (impulse_ns * math.cos(a), impulse_ns * math.sin(a)))
    z_star = np.asarray(z_star, float)
    walker.reset(gait, z_star)
    dz, recovered = 0.0, None
    try:
        for k in range(strides + 1):
            out = walker.stride(gait, push if k == 0 else None)
            err = float(np.linalg.norm(out.z_next - z_star))
            if k == 0:
                dz = err
            if recovered is None and err < recovered_tol:
                recovered = k + 1
    except GaitFailure as exc:
        return PushTrial(direction_deg, phase, impulse_ns, True, str(exc), dz, None)
    return PushTrial(direction_deg, phase, impulse_ns, False, "", dz, recovered)


def push_study(spec: WalkerSpec, gait: GaitParams, z_star, config: PushConfig, engine: Engine | None = None,
               progress: bool = True) -> PushResult:
    """Push primitive ``gait`` at ``config.phases`` phases and in ``config.directions`` directions.

    Args:
        spec: the walker.
        gait: the primitive's GaitParams (``config.primitive`` names it).
        z_star: the primitive's fixed point (rad/s).
        config: the ``[push]`` settings (validated here).
        engine: where the trials run (``sweep.Engine``; default: this process).
        progress: show a progress bar.
    Returns:
        PushResult.
    Raises:
        ConfigError: a bad setting.
    """
    config.validate("push.")
    c = config
    tasks = [(360.0 * d / c.directions, k / c.phases, float(c.impulse_ns), c.strides, c.recovered_tol)
             for d in range(c.directions) for k in range(c.phases)]
    trials = (engine or Engine()).map(pushed_trial, tasks, shared=(spec, gait, tuple(map(float, z_star))),
                                      desc=f"push {c.primitive}", progress=progress, unit="trial")
    bound = gait_bound(spec, gait, z_star)
    trials = [dataclasses.replace(t, bound_ns=bound.at(t.phase, t.direction_deg)) for t in trials]
    return PushResult(c.primitive, float(c.impulse_ns), c.strides, tuple(trials), c.directions)


@dataclass(frozen=True)
class SurvivablePush:
    """The largest push a primitive survives, by direction: in each direction, the largest impulse
    (to ``tol``) at which none of the ``phases`` pushed walks falls. By bisection on [0, max_ns]
    (``search`` "bisect": it assumes that a walk which survives an impulse survives every smaller
    one in that direction, which pushes near a slip need not), or the envelope on the grid tol,
    2 tol, ... ("scan": every push up to it survived, and ``by_phase[d][k]`` the same at phase
    k / phases alone, with the bound there in ``bound_by_phase``); ``max_ns`` itself survived reads
    as "at least max_ns"."""

    primitive: str
    directions_deg: tuple[float, ...]
    survivable_ns: tuple[float, ...]
    phases: int
    strides: int
    max_ns: float
    tol: float
    bound_ns: tuple[float, ...] = ()  # the least bound over the phases, per direction (inf: none)
    search: str = "bisect"
    by_phase: tuple[tuple[float, ...], ...] = ()  # "scan": per direction, per phase (N s)
    bound_by_phase: tuple[tuple[float, ...], ...] = ()  # "scan": the bound there (inf: none)


def survivable_push(spec: WalkerSpec, gait: GaitParams, z_star, primitive: str, config: SurvivableConfig,
                    engine: Engine | None = None, progress: bool = True) -> SurvivablePush:
    """The largest survivable push of one primitive in each of ``config.directions`` directions
    (the report's polar plot): bisection on the impulse or a scan up its grid (``config.search``),
    all trials of a round as one sweep.

    Args:
        spec, gait, z_star: as for ``push_study``; primitive: its name.
        config: the search's settings (validated here).
        engine, progress: where the trials run; a progress bar.
    Returns:
        SurvivablePush.
    Raises:
        ConfigError: a bad count, bound or search.
    """
    config.validate("")
    c, engine = config, engine or Engine()
    dirs = [360.0 * d / c.directions for d in range(c.directions)]
    shared = (spec, gait, tuple(map(float, z_star)))

    def falls(cells, impulse, r):
        """Whether each (direction, phase) cell's walk at its impulse falls (one sweep)."""
        tasks = [(dirs[d], k / c.phases, float(impulse[d, k]), c.strides, PushConfig().recovered_tol) for d, k in cells]
        trials = engine.map(pushed_trial, tasks, shared=shared, desc=f"survivable push {primitive} (round {r})",
                            progress=progress, unit="trial")  # (only whether a walk falls counts here)
        return [t.fell for t in trials]
    bound = gait_bound(spec, gait, z_star)
    bounds = np.array([[bound.at(k / c.phases, d) for k in range(c.phases)] for d in dirs])
    least = tuple(map(float, bounds.min(axis=1)))
    if c.search == "scan":
        cell = _scanned(falls, c)
        return SurvivablePush(primitive, tuple(dirs), tuple(map(float, cell.min(axis=1))), c.phases, c.strides,
                              float(c.max_ns), float(c.tol), least, c.search, tuple(map(tuple, cell.tolist())),
                              tuple(map(tuple, bounds.tolist())))
    return SurvivablePush(primitive, tuple(dirs), tuple(map(float, _bisected(falls, c))), c.phases, c.strides,
                          float(c.max_ns), float(c.tol), least, c.search)


def _bisected(falls, c: SurvivableConfig) -> np.ndarray:
    """Per direction, the largest impulse (to tol) at which none of its phases' walks falls, by
    bisection on [0, max_ns], all directions' trials of a round as one sweep.

    Args:
        falls: (cells, impulses (directions, phases), round) -> whether each cell's walk fell.
        c: the search's settings.
    Returns:
        (directions,) array (N s).
    """
    lo, hi = np.zeros(c.directions), np.full(c.directions, float(c.max_ns))
    probe = hi.copy()  # first round: does the top survive?
    active, r = list(range(c.directions)), 0
    while active:
        r += 1
        fell = falls([(d, k) for d in active for k in range(c.phases)], np.repeat(probe[:, None], c.phases, 1), r)
        for i, d in enumerate(active):
            if any(fell[i * c.phases:(i + 1) * c.phases]):
                hi[d] = probe[d]
            else:
                lo[d] = probe[d]
        active = [d for d in active if hi[d] - lo[d] > c.tol]
        probe = (lo + hi) / 2
    return lo


def _scanned(falls, c: SurvivableConfig) -> np.ndarray:
    """The envelope of each (direction, phase) cell: pushes of tol, 2 tol, ... up to max_ns, each
    cell until its first fall; the largest impulse before it (max_ns where none fell).

    Args:
        falls: (cells, impulses (directions, phases), round) -> whether each cell's walk fell.
        c: the search's settings.
    Returns:
        (directions, phases) array (N s).
    """
    levels = [min(round(i * c.tol, 9), c.max_ns) for i in range(1, math.ceil(c.max_ns / c.tol - 1e-9) + 1)]
    cell = np.full((c.directions, c.phases), float(c.max_ns))
    alive = [(d, k) for d in range(c.directions) for k in range(c.phases)]
    for r, (before, level) in enumerate(zip([0.0] + levels, levels), 1):
        if not alive:
            break
        fell = falls(alive, np.full(cell.shape, level), r)
        for (d, k), f in zip(alive, fell):
            if f:
                cell[d, k] = before
        alive = [a for a, f in zip(alive, fell) if not f]
    return cell
