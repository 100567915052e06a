"""Fig. 4: drift error vs stride for one sequence of the drift study, NWA (blue) and AWAF (red)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figure import FigureResult, new_figure


def plot_drift(result, sequence: int = 0, path: str | Path | None = None) -> FigureResult:
    """Fig. 4: CoM position error after each stride of ``sequence`` on a log scale (strides 1..N;
    the start has no error). Built without pyplot (no display needed).

    Args:
        result: a ``DriftResult`` of the drift study.
        sequence: which sequence to draw.
        path: write the figure there if given.
    Returns:
        FigureResult.
    """
    fig = new_figure(figsize=(6.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    strides = np.arange(1, result.length + 1)
    ax.semilogy(strides, result.nwa_errors[sequence, 1:], color="tab:blue", label="NWA")
    ax.semilogy(strides, result.awaf_errors[sequence, 1:], color="tab:red", label="AWAF")
    ax.set_xlabel("stride")
    ax.set_ylabel("CoM position error [m]")
    ax.set_title(f"Drift error, sequence {sequence} (seed {result.seed})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    out = FigureResult(fig, ax)
    if path is not None:
        out.save(path)
    return out
