"""Executing a plan on the exact reduced map (paper Section V-B; docs/architecture.md §6).

The plan's primitive sequence is run from the plan's root pose and z on the exact reduced map (17),
and the CoM at the end of every stride is compared with the plan's prediction. On the full-order
dynamics and in MuJoCo a plan is walked by ``policy.run`` on a walker.
"""

from __future__ import annotations

import numpy as np

from ..arc import ArcMap, advance
from ..planning.environment import Environment
from ..planning.plan import Plan
from ..policy import Execution, judge


def execute_reduced(plan: Plan, env: Environment | None, waf: ArcMap) -> Execution:
    """Run a plan on the exact reduced map (17) and compare with its prediction.

    Args:
        plan: the Plan.
        env: its Environment, or None.
        waf: the exact map, (p, Z) -> ArcBatch.
    Returns:
        Execution with mode "reduced" (a state where the map is infeasible ends it, as a fall).
    """
    pose = plan.poses[0].copy()
    z = plan.z[0].copy()
    xy, zs, failure = [pose[:2].copy()], [z.copy()], ""
    for k, p in enumerate(plan.primitives):
        arc = waf(int(p), z[None, :])
        if not arc.ok[0]:
            failure = f"stride {k}: the robot falls (reduced map infeasible at z = {z.tolist()})"
            break
        pose = advance(pose, arc)[0]
        z = arc.z_next[0]
        xy.append(pose[:2].copy())
        zs.append(z.copy())
    xy = np.array(xy)
    m = len(xy) - 1
    drift = np.linalg.norm(xy[1:] - plan.poses[1:m + 1, :2], axis=1)
    collision, reached, _ = judge(env, xy, xy[-1], failure)
    return Execution("reduced", m, plan.poses[:, :2], xy, xy, drift, collision, reached, bool(failure), failure,
                     np.array(zs), np.asarray(plan.primitives[:m], dtype=np.int64))
