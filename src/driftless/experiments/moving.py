"""The moving-obstacles study of the report: how often a walk through a scene with movers reaches
its goal untouched, against the movers' speed and against their number, for the receding-horizon
navigator and for its baseline, a static plan replanned with the movers seen standing where they
are (docs/architecture.md §10).

Each point is a robustness study on the nominal plant without pushes (``experiments.robustness``):
``trials`` trials, each drawing the movers' starts (and wandering) from its seed. A trial succeeds
when it reaches the goal with no collision and no fall. The scene's variants are
``Environment.with_mover_speed`` (every mover at one speed) and ``Environment.with_movers`` (its
first n movers at their own speeds).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..planning.environment import Environment
from ..sweep import Engine
from ..walk.spec import WalkerSpec
from .robustness import RobustnessConfig, robustness_studies


@dataclass(frozen=True)
class MovingCurves:
    """Success rates of the report's moving-obstacles figure.

    scene: the scene's name; speeds: the movers' speeds (m/s); counts: the numbers of movers;
    success_speed, success_count: {policy: success rate at each point}; collisions_speed,
    collisions_count: {policy: trials that touched an obstacle at each point}; trials, seed: per
    point; robot_speed: the straight gait's walking speed (m/s); wall_s: seconds.
    """

    scene: str
    speeds: tuple[float, ...]
    counts: tuple[int, ...]
    success_speed: dict
    success_count: dict
    collisions_speed: dict
    collisions_count: dict
    trials: int
    seed: int
    robot_speed: float
    wall_s: float

    def to_dict(self) -> dict:
        """The curves as JSON-friendly data."""
        return {"scene": self.scene, "speeds": list(self.speeds), "counts": list(self.counts),
                "success_speed": self.success_speed, "success_count": self.success_count,
                "collisions_speed": self.collisions_speed, "collisions_count": self.collisions_count,
                "trials": self.trials, "seed": self.seed, "robot_speed": self.robot_speed, "wall_s": self.wall_s}


def scene_variants(env: Environment, speeds, counts) -> dict:
    """{("speed", v): every mover at v m/s, ("count", n): the first n movers} of ``env``.

    Raises:
        ConfigError: a speed outside (0, 10] m/s, or a count above the scene's movers.
    """
    return {("speed", float(v)): env.with_mover_speed(v) for v in speeds} | {
        ("count", int(n)): env.with_movers(int(n)) for n in counts}


def _success(trials) -> float:
    return sum(t.reached and not t.collision and not t.fell for t in trials) / len(trials) if trials else 0.0


def moving_curves(spec: WalkerSpec, gaits, variants: dict, runs: dict, trials: int, seed: int, robot_speed: float,
                  engine: Engine | None = None, progress: bool = True) -> MovingCurves:
    """Success rate against the movers' speed and number, for each policy.

    Args:
        spec: the nominal walker; gaits: the library's gaits.
        variants: ``scene_variants``'s scenes.
        runs: {variant key: {policy: (plan, inputs)}}, as ``Pipeline.robustness_run`` gives them
            for that variant (policies "horizon" and "replan").
        trials, seed: per point; robot_speed: the straight gait's speed (m/s), for the figure.
        engine: where the trials run; progress: show progress bars.
    Returns:
        MovingCurves.
    """
    t0 = time.perf_counter()
    points = [(key, policy) for key in variants for policy in runs[key]]
    studies = [(*runs[key][policy][:1], variants[key], RobustnessConfig(trials, seed, 0.0, 0.0, 0.0, 8, policy),
                runs[key][policy][1]) for key, policy in points]
    results = robustness_studies(spec, gaits, studies, engine, progress, "moving obstacles")
    success = {"speed": {}, "count": {}}
    collisions = {"speed": {}, "count": {}}
    for (key, policy), res in zip(points, results):
        success[key[0]].setdefault(policy, []).append(_success(res.trials))
        collisions[key[0]].setdefault(policy, []).append(sum(t.collision for t in res.trials))
    speeds = tuple(k[1] for k in variants if k[0] == "speed")
    counts = tuple(k[1] for k in variants if k[0] == "count")
    name = next(iter(variants.values())).name if variants else ""
    return MovingCurves(name, speeds, counts, success["speed"], success["count"], collisions["speed"],
                        collisions["count"], trials, seed, robot_speed, time.perf_counter() - t0)
