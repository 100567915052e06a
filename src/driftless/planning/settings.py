"""The planner's settings (``[planner]``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError
from ..schema import SEED_MAX, Section, bounded


@dataclass(frozen=True)
class PlannerConfig(Section):
    """RRT settings (Section V-B).

    max_iter: N, the most iterations (random samples).
    seed: seed of the samples.
    goal_bias: probability that a sample is the goal itself (0: the paper's plain RRT).
    dwell: N_d, the least number of strides between two switches of primitive (the pipeline
        raises it to the certificate's N_d).
    sensing: what the robot knows of moving obstacles: "full" (their motion) or "range" (only
        those within sensing_range_m (m), predicted at the velocity they have when seen).
    """

    max_iter: int = bounded(20000, 1, 10_000_000)
    seed: int = bounded(0, 0, SEED_MAX)
    goal_bias: float = bounded(0.0, 0.0, 1.0, hi_open=True)
    dwell: int = bounded(1, 1, 1000)
    sensing: str = "full"
    sensing_range_m: float = bounded(5.0, 0.0, 1e6, lo_open=True)

    def check(self, prefix: str = ""):
        """The sensing is known.

        Args:
            prefix: prepended to field names in messages.
        """
        if self.sensing not in ("full", "range"):
            raise ConfigError(f"{prefix}sensing: expected full or range, got {self.sensing!r}", prefix + "sensing",
                              self.sensing)
