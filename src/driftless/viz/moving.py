"""The moving-obstacles figure: success rate against the movers' speed and against their number,
the receding-horizon navigator against the replanned static plan
(``experiments.moving.moving_curves``)."""

from __future__ import annotations

from pathlib import Path

from .figure import FigureResult, rate_panels

STYLE = {"horizon": dict(color="tab:green", marker="o", label="receding horizon"),
         "replan": dict(color="tab:red", marker="s", label="static plan, replanned")}


def plot_moving(curves, path: str | Path | None = None) -> FigureResult:
    """Two panels of success rate (%, reached with no collision and no fall): against the movers'
    speed (m/s, the robot's own marked) and against the number of movers. Built without pyplot.

    Args:
        curves: a ``MovingCurves``.
        path: write the figure there if given.
    Returns:
        FigureResult (its ax is the speed panel).
    """
    out = rate_panels([(curves.speeds, curves.success_speed), (curves.counts, curves.success_count)], STYLE,
                      f"reached, untouched [% of {curves.trials} trials]")
    ax_v, ax_n = out.fig.axes
    ax_v.axvline(curves.robot_speed, color="0.5", ls="--", lw=1)
    ax_v.text(curves.robot_speed, 50, " the robot's speed", color="0.4", fontsize=8, rotation=90, va="center")
    ax_v.set_xlabel("movers' speed [m/s]")
    ax_v.set_title(f"'{curves.scene}', every mover at one speed", fontsize=9)
    ax_n.set_xlabel("movers")
    ax_n.set_title(f"'{curves.scene}', its first n movers", fontsize=9)
    ax_n.set_xticks(list(curves.counts))
    if path is not None:
        out.save(path)
    return out
