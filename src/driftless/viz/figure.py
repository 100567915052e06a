"""The object every plotting function returns: the figure and its axes, so callers can restyle;
and the one door to matplotlib (``new_figure``, ``patches``, ``animation``), which is imported on
the first figure drawn, so the commands that draw nothing (plan, execute, navigate, ...) start
without it (about 0.7 s sooner)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..artifacts import atomic_write, check_output_path

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def new_figure(**kwargs) -> Figure:
    """A matplotlib ``Figure`` (no pyplot, no window): matplotlib is loaded here on first use.

    Args:
        kwargs: ``matplotlib.figure.Figure``'s (figsize, layout, ...).
    Returns:
        Figure.
    """
    from matplotlib.figure import Figure
    return Figure(**kwargs)


def patches():
    """The ``matplotlib.patches`` module (loaded on first use)."""
    import matplotlib.patches
    return matplotlib.patches


def animation():
    """The ``matplotlib.animation`` module, with the Agg backend selected (loaded on first use)."""
    import matplotlib
    import matplotlib.animation
    matplotlib.use("Agg")
    return matplotlib.animation


def rate_panels(panels, style: dict, ylabel: str) -> FigureResult:
    """Two panels side by side of rates in % (y shared, -5 to 105 %), a line per policy, the
    legend in the left one; the caller labels the x axes.

    Args:
        panels: two (x values, {policy: rates as fractions}).
        style: {policy: line style}; a policy without one is labelled with its name.
        ylabel: the left panel's y label.
    Returns:
        FigureResult (its ax the left panel; ``fig.axes`` both).
    """
    fig = new_figure(figsize=(8.0, 3.4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (x, by_policy) in zip(axes, panels):
        for policy, rates in by_policy.items():
            ax.plot(x, [100 * r for r in rates], **style.get(policy, {"label": policy}))
        ax.set_ylim(-5, 105)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel(ylabel)
    axes[0].legend(loc="lower left")
    return FigureResult(fig, axes[0])


def format_length(m: float) -> str:
    """A distance for figures and pages: m from 1 m, mm, um below 0.01 mm, nm below 0.01 um; 3
    significant digits.

    Args:
        m: the distance (m).
    Returns:
        e.g. "2.57 m", "0.39 mm", "0.133 um" or "0.392 nm".
    """
    if abs(m) >= 1.0:
        return f"{m:.3g} m"
    if abs(m) >= 1e-5:
        return f"{m * 1e3:.3g} mm"
    return f"{m * 1e6:.3g} um" if abs(m) >= 1e-8 else f"{m * 1e9:.3g} nm"


@dataclass
class FigureResult:
    """A matplotlib figure and its main axes."""

    fig: Figure
    ax: Axes

    def save(self, path: str | Path, dpi: int = 150) -> Path:
        """Write the figure atomically, in the format of the file's suffix.

        Args:
            path: the output file (.png, .pdf, .svg, .jpg; a missing folder is refused).
            dpi: resolution of raster formats.
        Returns:
            The path written.
        Raises:
            ConfigError: an unknown suffix, a folder, or a missing folder.
        """
        path = check_output_path(path, FIGURE_SUFFIXES)
        fmt = path.suffix.lower().lstrip(".")
        return atomic_write(path, lambda tmp: self.fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=fmt))
