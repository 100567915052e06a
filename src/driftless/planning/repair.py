"""Plan repair: the rest of a plan's primitive sequence replayed from where the robot really is.

A replanning supervisor (``experiments.robustness.supervise``) first tries the remaining primitives
of the plan it follows from the measured pose and z, through the action model (AWAF: a few
microseconds a stride). When that walk stays in free space, keeps the dwell time and ends within
gamma of the goal, it is the new plan and no search is needed; otherwise the supervisor runs the
RRT (``planning.rrt.plan``) from the measured state.
"""

from __future__ import annotations

import time

import numpy as np

from ..arc import ActionModel, advance
from .environment import Environment
from .plan import Plan


def dwell_ok(primitives, dwell: int, root_primitive: int = -1, root_run: int | None = None) -> bool:
    """Whether a primitive sequence keeps the dwell time: every switch comes after at least
    ``dwell`` strides on the same primitive (counting the root's run on ``root_primitive``).

    Args:
        primitives: the sequence of primitive indices.
        dwell: N_d (>= 1).
        root_primitive, root_run: the primitive walked before the sequence and its strides so far
            (None: a robot free to switch).
    Returns:
        bool.
    """
    prev, run = (-1, dwell) if root_run is None or root_primitive < 0 else (int(root_primitive), int(root_run))
    for p in primitives:
        p = int(p)
        if p != prev:
            if prev >= 0 and run < dwell:
                return False
            prev, run = p, 0
        run += 1
    return True


def repair_plan(env: Environment, model: ActionModel, z0, primitives, dwell: int = 1, root_primitive: int = -1,
                root_run: int | None = None, config=None) -> Plan | None:
    """The sequence ``primitives`` replayed from ``env``'s start pose and ``z0`` as a plan, if it
    still reaches the goal.

    The walk stops at the first stride that ends within gamma of the goal.

    Args:
        env: the Environment whose start is the measured pose (its obstacles as the planner's).
        model: the action model.
        z0: the measured reduced state (rad/s).
        primitives: the remaining primitive indices of the plan being followed.
        dwell, root_primitive, root_run: the dwell time and the walk so far (``dwell_ok``).
        config: the PlannerConfig recorded in the plan (default: none).
    Returns:
        Plan (found, iterations 0) or None when an action fails, a segment leaves free space, the
        dwell is broken or the sequence ends away from the goal.
    """
    t0 = time.perf_counter()
    prims = [int(p) for p in primitives]
    goal = np.array(env.goal)
    pose, z = env.start_pose.astype(float), np.asarray(z0, float).reshape(2)
    poses, zs = [pose], [z]
    for n, p in enumerate(prims, 1):
        arc = model.batch(p, z[None])
        if not bool(np.asarray(arc.ok)[0]):
            return None
        nxt = advance(pose, arc)[0]
        if not env.segments_free(pose[None, :2], nxt[None, :2])[0]:
            return None
        pose, z = nxt, np.asarray(arc.z_next[0], float)
        poses.append(pose)
        zs.append(z)
        if np.hypot(*(pose[:2] - goal)) <= env.tolerance:
            prims = prims[:n]
            break
    else:
        return None
    if not dwell_ok(prims, dwell, root_primitive, root_run):
        return None
    P = np.array(poses)
    return Plan(found=True, poses=P, z=np.array(zs), primitives=np.array(prims, dtype=np.int64), iterations=0,
                nodes=len(P), closest=float(np.hypot(*(P[-1, :2] - goal))), action=model.name, env=env.name,
                config=config, tree_xy=P[:, :2].copy(), wall_s=time.perf_counter() - t0)
