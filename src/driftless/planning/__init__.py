"""RRT motion planning over walking-arc actions among obstacles (paper Section V-B, Fig. 5).

The figure lives in ``driftless.viz.fig5`` (matplotlib is loaded when it draws).
"""

from .environment import CircleObstacle, Environment, PolygonObstacle, load_environment
from .plan import Plan, load_plan, save_plan
from .rrt import plan
from .settings import PlannerConfig

__all__ = ["CircleObstacle", "Environment", "PolygonObstacle", "load_environment", "Plan", "load_plan",
           "save_plan", "PlannerConfig", "plan"]
