"""Experiments of Section V: the drift study (Table I), plan execution (Fig. 5) and the report.
The figures live in ``driftless.viz``."""

from .drift import DriftResult, draw_sequences, drift_study
from .execute import Execution, execute_full, execute_reduced

__all__ = ["DriftResult", "draw_sequences", "drift_study", "Execution", "execute_full", "execute_reduced"]
