"""RRT over walking-arc actions (paper Section V-B, Fig. 5).

Each node holds (X, Y, Theta), the reduced state z, its parent, the primitive applied on the parent
and the number of strides n since the last switch of primitive. Each iteration draws a point in free
space (with probability ``goal_bias`` the goal itself; 0 is the paper's plain RRT), takes the node
nearest to it in (X, Y), and expands it by every primitive the dwell time (13) allows: the node's own
primitive always, another one only if n >= N_d (the root may take any, unless it is given the
primitive it is walking and its run, as a replan is). A child is pruned when its
action is not ok or the CoM segment from the parent leaves free space. The search stops when a child
lies within gamma of the goal or after N = ``max_iter`` iterations.

Each node is expanded at most once: the actions are deterministic, so expanding it again would only
repeat its children. A tree whose every node is expanded stops early (found=False).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..arc import ActionModel, ArcBatch, advance
from ..errors import ConfigError
from .environment import Environment
from .plan import Plan
from .settings import PlannerConfig

_SAMPLE_CHUNK = 256


class _Tree:
    """Node arrays grown by doubling; ``open_x``, ``open_y`` hold a node's X, Y until it is expanded,
    then inf (separate arrays: the nearest-node search is the planner's inner loop)."""

    def __init__(self, pose0: np.ndarray, z0: np.ndarray, run0: int, prim0: int = -1, capacity: int = 1024):
        self.pose = np.empty((capacity, 3))
        self.z = np.empty((capacity, 2))
        self.parent = np.empty(capacity, dtype=np.int64)
        self.prim = np.empty(capacity, dtype=np.int64)
        self.run = np.empty(capacity, dtype=np.int64)
        self.open_x = np.empty(capacity)
        self.open_y = np.empty(capacity)
        self.n = 0
        self.add(pose0[None], z0[None], -1, np.array([prim0]), np.array([run0]))

    def add(self, pose, z, parent: int, prim: np.ndarray, run: np.ndarray):
        m = len(pose)
        if self.n + m > len(self.pose):
            for name in ("pose", "z", "parent", "prim", "run", "open_x", "open_y"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.empty_like(a)]))
        sl = slice(self.n, self.n + m)
        self.pose[sl], self.z[sl], self.parent[sl] = pose, z, parent
        self.prim[sl], self.run[sl] = prim, run
        self.open_x[sl], self.open_y[sl] = pose[:, 0], pose[:, 1]
        self.n += m

    def pop_nearest(self, x: float, y: float) -> int | None:
        """Index of the unexpanded node nearest to (x, y), marked expanded; None if there is none."""
        d = (self.open_x[: self.n] - x) ** 2 + (self.open_y[: self.n] - y) ** 2
        k = int(np.argmin(d))
        if not math.isfinite(d[k]):
            return None
        self.open_x[k] = self.open_y[k] = np.inf
        return k

    def path(self, k: int) -> np.ndarray:
        idx = [k]
        while self.parent[idx[-1]] >= 0:
            idx.append(int(self.parent[idx[-1]]))
        return np.array(idx[::-1])


def _samples(env: Environment, rng: np.random.Generator, goal_bias: float):
    goal = np.array(env.goal)
    while True:
        pts = env.sample_free(rng, _SAMPLE_CHUNK)
        pts[rng.random(_SAMPLE_CHUNK) < goal_bias] = goal
        yield from pts


def plan(env: Environment, model: ActionModel, z0, config: PlannerConfig = PlannerConfig(),
         root_primitive: int = -1, root_run: int | None = None) -> Plan:
    """Plan from ``env``'s start pose with reduced state ``z0`` to within gamma of its goal.

    Args:
        env: the Environment (start pose, goal, obstacles).
        model: the action model (NWA, WAF, AWAF).
        z0: the reduced state at the start (rad/s).
        config: the PlannerConfig.
        root_primitive, root_run: the primitive the robot is walking at the start and the strides
            it has walked on it since its last switch (a replan from a walk in progress): the root
            then switches only once root_run >= N_d. Default: a robot at rest, free to take any.
    Returns:
        Plan.
    Raises:
        ConfigError: a root_primitive that is not one of the model's.
    """
    config.validate()
    t0 = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    goal = np.array(env.goal)
    if root_run is None or root_primitive < 0:
        root_primitive, root_run = -1, config.dwell
    elif not 0 <= root_primitive < len(model.primitives):
        raise ConfigError(f"root_primitive: expected 0..{len(model.primitives) - 1}, got {root_primitive!r}",
                          "root_primitive", root_primitive)
    tree = _Tree(env.start_pose, np.asarray(z0, dtype=float).reshape(2), root_run, root_primitive)
    all_prims = np.arange(len(model.primitives))
    best = 0
    closest = float(np.hypot(*(tree.pose[0, :2] - goal)))
    found = closest <= env.tolerance
    iterations = 0
    samples = _samples(env, rng, config.goal_bias)
    while not found and iterations < config.max_iter:
        iterations += 1
        x, y = next(samples)
        k = tree.pop_nearest(x, y)
        if k is None:
            break
        prims = all_prims if tree.run[k] >= config.dwell else tree.prim[k : k + 1]
        arc = ArcBatch.concat([model.batch(int(p), tree.z[k : k + 1]) for p in prims])
        child = advance(tree.pose[k], arc)
        keep = np.asarray(arc.ok, dtype=bool).copy()
        if keep.any():
            keep[keep] = env.segments_free(tree.pose[k, :2], child[keep, :2])
        if not keep.any():
            continue
        prims, child = prims[keep], child[keep]
        run = np.where(prims == tree.prim[k], tree.run[k] + 1, 1)
        first = tree.n
        tree.add(child, arc.z_next[keep], k, prims, run)
        d = np.hypot(child[:, 0] - goal[0], child[:, 1] - goal[1])
        j = int(np.argmin(d))
        if d[j] < closest:
            best, closest = first + j, float(d[j])
            found = closest <= env.tolerance
    idx = tree.path(best)
    return Plan(
        found=bool(found),
        poses=tree.pose[idx].copy(),
        z=tree.z[idx].copy(),
        primitives=tree.prim[idx[1:]].copy(),
        iterations=iterations,
        nodes=tree.n,
        wall_s=time.perf_counter() - t0,
        closest=closest,
        action=model.name,
        env=env.name,
        config=config,
        tree_xy=tree.pose[: tree.n, :2].copy(),
    )
