"""A replan from the measured state: the repaired rest of the plan, else RRT searches over AWAF
in narrowing spaces, within a bounded budget of iterations."""

from __future__ import annotations

import dataclasses
import math

from ..errors import ConfigError
from ..planning.repair import repair_plan
from ..planning.settings import PlannerConfig
from ..planning.rrt import plan as rrt_plan
from ..schema import SEED_MAX


def replan(spaces, xy, heading: float, awaf, z, rest, dwell: int, prim: int, run: int, planner: PlannerConfig,
           restarts: int):
    """A plan from the measured CoM ``xy``, heading (rad) and z: the repaired rest of the plan, else
    an RRT search, in the first of ``spaces`` (obstacles inflated by the supervisor's margins) and,
    when the CoM is already inside its margins or the search's tree runs out of strides there (a
    push can leave the robot where every stride the margins allow is blocked), in the next, down to
    the free space itself. A search that uses up its ``planner.max_iter`` iterations is restarted
    with the next seed (an RRT's iteration count is heavy-tailed, and a fresh short search ends the
    tail sooner than one long search does); all searches of a replan together run at most
    ``restarts`` x max_iter iterations, which bounds its wall time.

    Args:
        spaces: Environments in order of preference; xy: the CoM (m); heading: rad; awaf: the
            action model; z: the reduced state to plan from (rad/s); rest: the plan's remaining
            primitives; dwell, prim, run: N_d and the primitive being walked with its strides so
            far; planner: the searches' PlannerConfig; restarts: the budget in searches.
    Returns:
        (plan, repaired): the plan (``found`` False when no search finds one; None when the CoM is
        not in any of the spaces) and whether it is a repair.
    """
    new, budget, j = None, restarts * planner.max_iter, 0
    for space in spaces:
        try:
            start = dataclasses.replace(space, start=(float(xy[0]), float(xy[1])), heading_deg=math.degrees(heading))
        except ConfigError:
            continue
        rep = repair_plan(start, awaf, z, rest, dwell, prim, run, planner)
        if rep is not None:
            return rep, True
        while budget > 0:
            cfg = dataclasses.replace(planner, seed=(planner.seed + j) % (SEED_MAX + 1),
                                      max_iter=min(planner.max_iter, budget))
            new, j = rrt_plan(start, awaf, z, cfg, root_primitive=prim, root_run=run), j + 1
            if new.found:
                return new, False
            budget -= new.iterations
            if new.iterations < cfg.max_iter:
                break  # the tree ran out of strides: none is free here from this state
    return new, False
