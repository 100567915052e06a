"""Experiments of Section V and beyond: the drift study (Table I), plans on the reduced map, the
push and robustness studies, MuJoCo's section and the report. The figures live in ``driftless.viz``;
plans are walked by ``driftless.policy.run``."""

from .drift import DriftResult, draw_sequences, drift_study
from .execute import execute_reduced

__all__ = ["DriftResult", "draw_sequences", "drift_study", "execute_reduced"]
