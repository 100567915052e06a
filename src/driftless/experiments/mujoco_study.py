"""The report's MuJoCo section: R1 on MuJoCo's plant against its fixed point and the rigid impact
map, and a plan walked open loop and under the replanning supervisor (docs/mujoco.md)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import GaitFailure
from ..planning.environment import Environment
from ..planning.plan import Plan
from ..policy import Execution, OpenLoop, run
from ..walk.spec import WalkerSpec
from .robustness import Supervision


@dataclass(frozen=True)
class MujocoStudy:
    """The report's MuJoCo section.

    z_star: R1's fixed point on the model; z_mujoco: (n, 2) z after each of R1's strides in MuJoCo
    from z*_1; stride_time_s: R1's mean stride time in MuJoCo; impact_error: (n,) max abs of the
    measured qd ``[mujoco] impact_settle_s`` after each stride's first touchdown minus the rigid
    map's qd+; open_loop: the Execution of the plan open loop in MuJoCo; replanned: its Execution
    under the replanning supervisor; wall_s: seconds.
    """

    z_star: np.ndarray
    z_mujoco: np.ndarray
    stride_time_s: float
    impact_error: np.ndarray
    open_loop: Execution
    replanned: Execution
    wall_s: float


def mujoco_study(spec: WalkerSpec, gaits, z_star, plan: Plan, env: Environment, supervision: Supervision,
                 strides: int = 20) -> MujocoStudy:
    """R1 in MuJoCo against its fixed point and the rigid impact map, and the plan open loop and
    under the replanning supervisor.

    Args:
        spec: the MuJoCo walker (engine "mujoco"); gaits: the library's gaits (R1 first);
        z_star: z*_1; plan: a found Plan; env: its Environment; supervision: the supervisor's;
        strides: how many strides of R1.
    Returns:
        MujocoStudy (a fall of R1 ends its walk early; the z and impacts before it are kept).
    """
    t0 = time.perf_counter()
    w = spec.build()
    w.reset(gaits[0], np.asarray(z_star, float), (0.0, 0.0, 0.0))
    z, durations, impact_error = [], [], []
    for _ in range(strides):
        try:
            o = w.stride(gaits[0])
        except GaitFailure:
            break
        z.append(o.z_next)
        durations.append(o.duration)
        impact_error.append(o.impact_error)
    open_loop = run(plan, env, w, OpenLoop(gaits), None, "mujoco")
    replanned = run(plan, env, w, supervision.policy(gaits), None, "mujoco+replan")
    return MujocoStudy(np.asarray(z_star, float), np.array(z).reshape(-1, 2),
                       float(np.mean(durations)) if durations else float("nan"), np.array(impact_error), open_loop,
                       replanned, time.perf_counter() - t0)
