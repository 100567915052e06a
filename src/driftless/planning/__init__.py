"""RRT motion planning over walking-arc actions among obstacles (paper Section V-B, Fig. 5).

The figure lives in ``driftless.planning.plot`` (imports matplotlib).
"""

from .environment import CircleObstacle, Environment, PolygonObstacle, load_environment
from .rrt import Plan, PlannerConfig, plan

__all__ = ["CircleObstacle", "Environment", "PolygonObstacle", "load_environment", "Plan",
           "PlannerConfig", "plan"]
