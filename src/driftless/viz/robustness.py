"""The robustness figures: reach rate against the push impulse and against the model error, open
loop against replanning (``experiments.robustness.robustness_curves``), and the largest survivable
push by direction (``experiments.push.survivable_push``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figure import FigureResult, new_figure, rate_panels

STYLE = {"open-loop": dict(color="tab:blue", marker="o", label="open loop"),
         "replan": dict(color="tab:red", marker="s", label="replanning")}


def plot_robustness(curves, path: str | Path | None = None) -> FigureResult:
    """Two panels of reach rate (%): against the push impulse (N s, every K strides, on plants of
    the set mass and length errors) and against the mass error (%, lengths at a fixed ratio of it).
    Built without pyplot.

    Args:
        curves: a ``RobustnessCurves``.
        path: write the figure there if given.
    Returns:
        FigureResult (its ax is the push panel).
    """
    s = curves.settings
    errors = [100 * f for f in curves.mass_errors]
    out = rate_panels([(curves.push_ns, curves.reach_push), (errors, curves.reach_error)], STYLE,
                      f"reached the goal [% of {s['trials']} trials]")
    ax_push, ax_err = out.fig.axes
    ax_push.set_xlabel(f"push every {s['push_every']} strides [N s]")
    ax_push.set_title(f"plant: mass +-{100 * s['push_mass_error']:.0f} %, length +-{100 * s['push_length_error']:.0f} %",
                      fontsize=9)
    ax_err.set_xlabel("mass error F [%]")
    ax_err.set_title(f"no pushes; length error {s['length_per_mass']:g} F", fontsize=9)
    if path is not None:
        out.save(path)
    return out


def plot_survivable_push(results, path: str | Path | None = None) -> FigureResult:
    """Polar plot of the largest survivable push by direction (``experiments.push.survivable_push``),
    one closed curve per primitive, and dashed in the same colour its bound (``walk.bound``: the
    gait's zero dynamics carried over the stance toe, least over the phases; drawn where it is
    finite and within the plot); 0 deg is the robot's heading, 90 deg its left. Built without pyplot.

    Args:
        results: SurvivablePush per primitive (same directions).
        path: write the figure there if given.
    Returns:
        FigureResult.
    """
    fig = new_figure(figsize=(4.6, 4.4), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    top = 0.0
    for res in results:
        a = np.radians(list(res.directions_deg) + [res.directions_deg[0]])
        r = list(res.survivable_ns) + [res.survivable_ns[0]]
        line, = ax.plot(a, r, marker="o", ms=3, label=res.primitive)
        top = max(top, res.max_ns)
        if res.bound_ns:
            b = list(res.bound_ns) + [res.bound_ns[0]]
            ax.plot(a, [x if x <= res.max_ns else np.nan for x in b], ls="--", lw=1, color=line.get_color(),
                    label=f"{res.primitive} bound")
    ax.set_ylim(0, top)
    ax.set_theta_zero_location("N")  # forward up
    ax.set_title(f"largest push survived at all {results[0].phases} phases [N s]" if results else "no results",
                 fontsize=9)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.1), fontsize=8)
    out = FigureResult(fig, ax)
    if path is not None:
        out.save(path)
    return out
