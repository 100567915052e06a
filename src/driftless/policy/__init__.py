"""Policies: how a plan is followed on a walker (open loop, or replanned stride by stride), and
the one loop that walks it, ``run``, with its record ``Execution``."""

from .execution import Execution, Policy, judge, run
from .open_loop import OpenLoop
from .settings import SupervisorConfig
from .supervisor import ReplanningSupervisor, SupervisorInputs

POLICIES = ("open-loop", "replan", "horizon")

__all__ = ["Execution", "Policy", "judge", "run", "OpenLoop", "SupervisorConfig", "ReplanningSupervisor",
           "SupervisorInputs", "POLICIES"]
