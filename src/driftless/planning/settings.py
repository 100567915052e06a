"""The planner's settings (``[planner]``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import SEED_MAX, Section, bounded


@dataclass(frozen=True)
class PlannerConfig(Section):
    """RRT settings (Section V-B).

    max_iter: N, the most iterations (random samples).
    seed: seed of the samples.
    goal_bias: probability that a sample is the goal itself (0: the paper's plain RRT).
    dwell: N_d, the least number of strides between two switches of primitive (the pipeline
        raises it to the certificate's N_d).
    """

    max_iter: int = bounded(20000, 1, 10_000_000)
    seed: int = bounded(0, 0, SEED_MAX)
    goal_bias: float = bounded(0.0, 0.0, 1.0, hi_open=True)
    dwell: int = bounded(1, 1, 1000)
