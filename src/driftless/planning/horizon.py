"""The receding-horizon search over walking arcs: the best H strides from the measured state among
standing and moving obstacles (docs/architecture.md §10).

From a pose, a reduced state z and a time, every primitive sequence of ``strides`` strides that
keeps the dwell time (no switch before N_d strides on a primitive, counting the run walked so far)
is predicted by the action model (AWAF), level by level so that sequences share their prefixes.
A stride is kept when its action is defined (z within B_R), its chord stays in the standing
obstacles' free space (inflated by the sway margin) and it clears the movers where they are while
it lasts (``spacetime.strides_clearance``); a sequence that reaches the goal region ends there.
Each kept sequence costs its end's walking distance to the goal (``cost_to_go``) plus a weight
times the time it takes, less a reward for the room it keeps from movers up to ``clearance_m``; the
search returns the cheapest. When no sequence is kept whole (a limit-cycle walker cannot stop and
wait), the deepest kept prefix is returned (the longest it can walk before it must leave the plan;
the most room from movers among equals), marked not free; when no stride is kept, the one clear of
walls and standing obstacles that keeps farthest from movers; when not even that exists, the first
stride that keeps farthest from walls and standing obstacles (``Environment.segments_clearance``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arc import ActionModel, advance
from ..schema import Section, bounded
from .cost_to_go import CostToGo
from .environment import Environment
from .spacetime import Prediction, strides_clearance


@dataclass(frozen=True)
class HorizonConfig(Section):
    """``[horizon]``: the receding-horizon planner (``planning.horizon``, ``policy.navigator``).

    strides: H, strides planned ahead at each stride; samples: instants of a stride's space-time
    check; grid_m: the cost-to-go grid's spacing (m); time_weight: metres of cost per second a
    sequence takes; clearance_m: room from movers beyond which more earns nothing (m);
    clearance_weight: cost per metre of that room missing; max_strides: a walk gives up after this
    many strides.
    """

    strides: int = bounded(5, 1, 8)
    samples: int = bounded(12, 2, 200)
    grid_m: float = bounded(0.1, 0.01, 10.0)
    time_weight: float = bounded(0.1, 0.0, 100.0)
    clearance_m: float = bounded(0.5, 0.0, 100.0)
    clearance_weight: float = bounded(5.0, 0.0, 1000.0)
    max_strides: int = bounded(400, 1, 100_000)


@dataclass(frozen=True)
class HorizonPlan:
    """The search's answer: ``primitives`` (the sequence), ``poses`` (len + 1, 3), ``z`` (len + 1,
    2), ``times`` (len + 1,) s; ``free``: it keeps every check; ``clearance``: the least room it
    keeps from movers (m, beyond what it needs); ``cost``; ``sequences``: how many were scored."""

    primitives: np.ndarray
    poses: np.ndarray
    z: np.ndarray
    times: np.ndarray
    free: bool
    clearance: float
    cost: float
    sequences: int


def _children(prims, runs, n_prims: int, dwell: int):
    """Every (parent, primitive, run) the dwell time allows from nodes (prims, runs)."""
    parent, prim, run = [], [], []
    for i, (p, r) in enumerate(zip(prims, runs)):
        for q in range(n_prims):
            if p < 0 or q == p:
                parent.append(i), prim.append(q), run.append(r + 1 if q == p else 1)
            elif r >= dwell:
                parent.append(i), prim.append(q), run.append(1)
    return np.array(parent, dtype=np.int64), np.array(prim, dtype=np.int64), np.array(run, dtype=np.int64)


def horizon_plan(space: Environment, awaf: ActionModel, pose, z, t0: float, movers: list[Prediction], required: float,
                 durations, cost: CostToGo, config: HorizonConfig, dwell: int, root_primitive: int = -1,
                 root_run: int = 0) -> HorizonPlan:
    """The cheapest free sequence of ``config.strides`` strides from (pose, z) at t0 (module docstring).

    Args:
        space: the standing obstacles' free space (inflated by the sway margin) and the goal.
        awaf: the action model; pose: (X, Y, Theta); z: the reduced state (rad/s, within B_R).
        t0: now (s); movers: their predictions; required: robot radius plus sway margin (m).
        durations: each primitive's stride time (s).
        cost: the cost-to-go; config: the ``[horizon]`` settings.
        dwell: N_d; root_primitive, root_run: the primitive walked now and its strides so far
            (-1: free to choose).
    Returns:
        HorizonPlan.
    """
    n_prims = len(durations)
    durations = np.asarray(durations, float)
    goal, tol = np.asarray(space.goal, float), space.tolerance
    # the tree, level by level: node arrays of each level
    levels = [dict(pose=np.asarray(pose, float)[None, :], z=np.asarray(z, float)[None, :], t=np.array([t0]),
                   prim=np.array([root_primitive]), run=np.array([root_run]), parent=np.array([-1]),
                   alive=np.array([True]), room=np.array([np.inf]), done=np.array([False]), still=np.array([True]),
                   defined=np.array([True]))]
    for _ in range(config.strides):
        L = levels[-1]
        open_ = np.flatnonzero(L["still"] & ~L["done"])  # (a sequence that touches a mover is kept as a fallback)
        if len(open_) == 0:
            break
        par, prim, run = _children(L["prim"][open_], L["run"][open_], n_prims, dwell)
        par = open_[par]
        pose1, z1, ok = np.empty((len(par), 3)), np.empty((len(par), 2)), np.zeros(len(par), bool)
        for p in range(n_prims):
            rows = np.flatnonzero(prim == p)
            if len(rows) == 0:
                continue
            arc = awaf.batch(p, L["z"][par[rows]])
            ok[rows] = np.asarray(arc.ok, bool)
            pose1[rows] = advance(L["pose"][par[rows]], arc)
            z1[rows] = np.where(ok[rows, None], arc.z_next, L["z"][par[rows]])
        ok_arc = ok.copy()
        p0 = L["pose"][par, :2]
        ok &= space.segments_free(p0, pose1[:, :2])
        t1 = L["t"][par] + durations[prim]
        room = np.minimum(strides_clearance(p0, pose1[:, :2], L["t"][par], durations[prim], movers, required,
                                            config.samples), L["room"][par])
        alive = ok & (room >= 0) & L["alive"][par]
        done = ok & (np.hypot(*(pose1[:, :2] - goal).T) <= tol)
        levels.append(dict(pose=pose1, z=z1, t=t1, prim=prim, run=run, parent=par, alive=alive, room=room, done=done,
                           still=ok, defined=np.isfinite(pose1[:, 0]) & (z1 == z1).all(axis=1) & ok_arc))
    return _best(levels, cost, config, space)


def _best(levels, cost: CostToGo, config: HorizonConfig, space: Environment) -> HorizonPlan:
    """The cheapest kept leaf (a node that reached the goal, or one of the last level), or, when
    none is kept, the node clear of walls and standing obstacles that keeps farthest from movers."""
    best, scored = None, 0
    for h, L in enumerate(levels[1:], 1):
        rows = np.flatnonzero(L["alive"] & (L["done"] | (h == len(levels) - 1)))
        if len(rows) == 0:
            continue
        scored += len(rows)
        c = _costs(L, rows, cost, config)
        j = int(np.argmin(c))
        if best is None or c[j] < best[0]:
            best = (float(c[j]), h, int(rows[j]))
    if best is not None:
        return _trace(levels, best[1], best[2], True, best[0], scored)
    # nothing is free to the horizon's end: the deepest sequence that is (a walker cannot stop: the
    # longest time before it must leave the plan), the most room from movers among equals; with none
    # free even for one stride, the sequence clear of walls and standing obstacles with the most room
    best, pick = (-np.inf, -np.inf), None
    for h, L in enumerate(levels[1:], 1):
        for i in np.flatnonzero(L["still"]):
            key = (h if L["alive"][i] else 0, float(L["room"][i]))
            if key > best:
                best, pick = key, (h, i)
    if pick is None:  # nothing keeps clear of the walls and standing obstacles: the first stride
        L = levels[1] if len(levels) > 1 else None  # that keeps farthest from them (a push, a corner)
        if L is None or not L["defined"].any():
            L = levels[0]  # not even one stride is defined (z far outside B_R)
            return HorizonPlan(np.zeros(0, np.int64), L["pose"], L["z"], L["t"], False, -np.inf, np.inf, 0)
        wall = space.segments_clearance(np.repeat(levels[0]["pose"][:, :2], len(L["pose"]), axis=0), L["pose"][:, :2])
        pick = (1, int(np.argmax(np.where(L["defined"], wall, -np.inf))))
    return _trace(levels, *pick, False, np.inf, 0)


def _costs(L, rows, cost: CostToGo, config: HorizonConfig) -> np.ndarray:
    go = np.where(L["done"][rows], 0.0, cost(L["pose"][rows, :2]))
    missing = np.maximum(0.0, config.clearance_m - np.minimum(L["room"][rows], config.clearance_m))
    return go + config.time_weight * L["t"][rows] + config.clearance_weight * missing


def _trace(levels, h, i, free: bool, c: float, scored: int) -> HorizonPlan:
    prims, poses, zs, ts, room = [], [], [], [], levels[h]["room"][i]
    while h > 0:
        L = levels[h]
        prims.append(int(L["prim"][i]))
        poses.append(L["pose"][i])
        zs.append(L["z"][i])
        ts.append(L["t"][i])
        i, h = int(L["parent"][i]), h - 1
    L0 = levels[0]
    poses.append(L0["pose"][0])
    zs.append(L0["z"][0])
    ts.append(L0["t"][0])
    return HorizonPlan(np.array(prims[::-1], np.int64), np.array(poses[::-1]), np.array(zs[::-1]), np.array(ts[::-1]),
                       free, float(room), c, scored)
