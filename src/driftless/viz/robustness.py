"""The robustness figure: reach rate against the push impulse and against the model error, open
loop against replanning (``experiments.robustness.robustness_curves``)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .figure import FigureResult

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
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    ax_push, ax_err = fig.subplots(1, 2, sharey=True)
    for policy, rates in curves.reach_push.items():
        ax_push.plot(curves.push_ns, [100 * r for r in rates], **STYLE.get(policy, {"label": policy}))
    for policy, rates in curves.reach_error.items():
        ax_err.plot([100 * f for f in curves.mass_errors], [100 * r for r in rates],
                    **STYLE.get(policy, {"label": policy}))
    ax_push.set_xlabel(f"push every {s['push_every']} strides [N s]")
    ax_push.set_title(f"plant: mass +-{100 * s['push_mass_error']:.0f} %, length +-{100 * s['push_length_error']:.0f} %",
                      fontsize=9)
    ax_err.set_xlabel("mass error F [%]")
    ax_err.set_title(f"no pushes; length error {s['length_per_mass']:g} F", fontsize=9)
    ax_push.set_ylabel(f"reached the goal [% of {s['trials']} trials]")
    for ax in (ax_push, ax_err):
        ax.set_ylim(-5, 105)
        ax.grid(True, alpha=0.3)
    ax_push.legend(loc="lower left")
    out = FigureResult(fig, ax_push)
    if path is not None:
        out.save(path)
    return out
