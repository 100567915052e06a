"""Experiments of Section V: the drift study (Table I) and its figure (Fig. 4)."""

from .drift import DriftResult, draw_sequences, drift_study
from .figures import DriftFigure, plot_drift

__all__ = ["DriftResult", "draw_sequences", "drift_study", "DriftFigure", "plot_drift"]
