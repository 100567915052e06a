"""Fig. 5: the environment, the RRT, the nominal plan (red circles) and the executed CoM path (blue)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import shapely

from ..planning.environment import CircleObstacle, Environment
from ..planning.plan import Plan
from .figure import FigureResult, new_figure, patches

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def _draw_environment(ax: Axes, env: Environment):
    Circle, PolygonPatch = patches().Circle, patches().Polygon
    xmin, xmax, ymin, ymax = env.bounds
    for obstacle, inflated in zip(env.obstacles, env.inflated):
        if isinstance(obstacle, CircleObstacle):
            patch = Circle(obstacle.center, obstacle.radius)
        else:
            patch = PolygonPatch(np.array(obstacle.points), closed=True)
        patch.set(facecolor="0.45", edgecolor="0.2", zorder=2)
        ax.add_patch(patch)
        ax.add_patch(PolygonPatch(np.array(shapely.get_coordinates(inflated.exterior)), closed=True,
                                  fill=False, edgecolor="0.6", linestyle=":", linewidth=0.8, zorder=2))
    ax.add_patch(PolygonPatch([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)], closed=True,
                              fill=False, edgecolor="k", linewidth=1.2))
    ax.add_patch(Circle(env.goal, env.tolerance, fill=False, edgecolor="k", linewidth=1.5, zorder=4,
                        label=f"goal (gamma = {env.tolerance:g} m)"))
    x, y, theta = env.start_pose
    ax.plot([x], [y], "ks", markersize=6, zorder=5, label="start")
    ax.annotate("", xy=(x + np.cos(theta), y + np.sin(theta)), xytext=(x, y), zorder=5,
                arrowprops={"arrowstyle": "->", "color": "k"})
    ax.set_xlim(xmin - 0.5, xmax + 0.5)
    ax.set_ylim(ymin - 0.5, ymax + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")


def plot_plan(env: Environment, plan: Plan | None = None, com: np.ndarray | None = None, *,
              show_tree: bool = True, ax: Axes | None = None, replans=None) -> FigureResult:
    """Fig. 5: ``env`` and optionally ``plan`` (tree light grey, path nodes as red circles) and an
    executed CoM path (blue line).

    Args:
        env: the environment.
        plan: the plan, or None.
        com: (n, 2) or wider executed CoM path (m), or None.
        show_tree: draw the RRT's nodes.
        ax: draw into these axes instead of a new figure.
        replans: [(stride, Plan)] of a supervised walk: each new plan as a thin orange line from
            where it was made (a cross), or None.
    Returns:
        FigureResult.
    """
    if ax is None:
        fig = new_figure(figsize=(7, 7))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    _draw_environment(ax, env)
    if plan is not None:
        if show_tree:
            ax.plot(plan.tree_xy[:, 0], plan.tree_xy[:, 1], ".", color="0.8", markersize=2, zorder=1,
                    label=f"RRT ({plan.nodes} nodes)")
        ax.plot(plan.poses[:, 0], plan.poses[:, 1], "o", markerfacecolor="none", markeredgecolor="r",
                markersize=4, zorder=6, label=f"plan ({plan.strides} strides)")
        ax.set_title(f"{env.name}: {plan.action} plan, " + ("found" if plan.found else
                     f"not found (closest {plan.closest:.2f} m)"))
    for n, (_, new) in enumerate(replans or ()):
        ax.plot(new.poses[:, 0], new.poses[:, 1], "-", color="tab:orange", linewidth=0.7, alpha=0.8, zorder=5,
                label=f"replans ({len(replans)})" if n == 0 else None)
        ax.plot(new.poses[0, 0], new.poses[0, 1], "x", color="tab:orange", markersize=4, zorder=6)
    if com is not None:
        com = np.asarray(com)
        ax.plot(com[:, 0], com[:, 1], "b-", linewidth=1.0, zorder=7, label="executed CoM")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    return FigureResult(fig, ax)
