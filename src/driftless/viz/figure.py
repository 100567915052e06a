"""The object every plotting function returns: the figure and its axes, so callers can restyle."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure


@dataclass
class FigureResult:
    fig: Figure
    ax: Axes

    def save(self, path: str | Path, dpi: int = 150) -> Path:
        """Write atomically (temporary name, then rename), format from the file's suffix."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.part")
        self.fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
        os.replace(tmp, path)
        return path
