"""The robustness study: one plan walked on many plants that are not the model, with pushes.

Each trial draws, from its own seed ``(seed, trial)``, a plant (``model.params.perturbed``: body
masses and link lengths within +-F of the model's, inertias scaled consistently) and, every K-th
stride, a horizontal push on the pelvis of F N s at a random phase of a random step of that stride
in a random world direction (``walk.Push``). The controller keeps the model's u* and gait
surfaces; the plant's own dynamics, impacts and kinematics run (``walk.WalkerSpec.with_plant``).
Policy "open-loop" walks the plan's primitives whatever happens; "replan" walks under the
stride-level replanning supervisor (``policy.ReplanningSupervisor``); "horizon" walks from the
start with the receding-horizon navigator (``policy.navigator``), planning H strides at every
stride. In a scene with moving obstacles each trial also draws the movers (``Environment.reseeded``
with a seed from the trial's). Trials are tasks of the sweep engine and depend only on their seed,
never on the order they run in.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.params import perturbed
from ..planning.environment import Environment
from ..planning.plan import ACTIONS, Plan
from ..policy.navigator import Navigation
from ..policy import POLICIES, OpenLoop, ReplanningSupervisor, SupervisorConfig, SupervisorInputs, run
from ..schema import SEED_MAX, Section, bounded, check_choice
from ..sweep import Engine
from ..walk.push import Push
from ..walk.spec import WalkerSpec


@dataclass(frozen=True)
class RobustnessConfig(Section):
    """``driftless robustness``: ``trials`` trials seeded by ``seed`` (trial i draws from
    (seed, i)); plants with each body's mass times U[1-F, 1+F] (``mass_error``) and each link
    length times U[1-F, 1+F] (``length_error``); a push of ``push_ns`` N s every ``push_every``-th
    stride; ``policy`` "open-loop", "replan" or "horizon"; the plan's ``actions``."""

    trials: int = bounded(20, 1, 1_000_000)
    seed: int = bounded(0, 0, SEED_MAX)
    mass_error: float = bounded(0.0, 0.0, 0.5, hi_open=True)
    length_error: float = bounded(0.0, 0.0, 0.5, hi_open=True)
    push_ns: float = bounded(0.0, 0.0, 1000.0)
    push_every: int = bounded(8, 1, 1_000_000)
    policy: str = "open-loop"
    actions: str = "awaf"

    def check(self, prefix: str = ""):
        """The policy and the actions are known.

        Args:
            prefix: prepended to field names in messages.
        """
        check_choice(prefix + "policy", self.policy, POLICIES)
        check_choice(prefix + "actions", self.actions, ACTIONS)


@dataclass(frozen=True)
class RobustnessTrial:
    """One trial: the outcome and the distance between the executed final CoM and the final CoM
    the plan predicted (m; NaN after a fall)."""

    reached: bool
    collision: bool
    fell: bool
    failure: str
    final_error_m: float
    replans: int

    @classmethod
    def of(cls, ex) -> "RobustnessTrial":
        """The trial of a walk's ``policy.Execution``."""
        return cls(bool(ex.reached_goal), bool(ex.collision), bool(ex.fell), ex.failure, ex.final_error_m,
                   ex.replan_count)


@dataclass(frozen=True)
class RobustnessResult:
    """The study's trials and settings."""

    trials: tuple[RobustnessTrial, ...]
    policy: str
    settings: dict
    wall_s: float

    def summary(self) -> dict:
        """The keys of ``driftless robustness --json`` (a contract): trials, reached, collisions,
        falls, reach_rate, final_error_m {mean, max} over the trials that did not fall (None when
        all fell), replans (mean per trial), policy and wall_s, plus the settings; falls_at lists
        each fall, {trial, failure}."""
        t = self.trials
        err = [x.final_error_m for x in t if not x.fell]
        return {"trials": len(t), "reached": sum(x.reached for x in t), "collisions": sum(x.collision for x in t),
                "falls": sum(x.fell for x in t), "reach_rate": sum(x.reached for x in t) / len(t) if t else 0.0,
                "final_error_m": {"mean": float(np.mean(err)) if err else None,
                                  "max": float(np.max(err)) if err else None},
                "replans": float(np.mean([x.replans for x in t])) if t else 0.0, "policy": self.policy,
                "wall_s": self.wall_s,
                "falls_at": [{"trial": i, "failure": x.failure} for i, x in enumerate(t) if x.fell]} | self.settings


@dataclass(frozen=True)
class Supervision:
    """The replanning policy as plain data for the sweep's tasks: its inputs and settings."""

    inputs: SupervisorInputs
    config: SupervisorConfig
    mode_suffix = "+replan"  # of an Execution's mode ("full+replan", "mujoco+replan")

    def policy(self, gaits) -> ReplanningSupervisor:
        """The supervisor over ``gaits``."""
        return ReplanningSupervisor(gaits, self.inputs, self.config)

    def longest(self, plan: Plan) -> int:
        """The most strides a walk of ``plan`` may take (``max_strides_factor`` times its own)."""
        return self.config.max_strides_factor * len(plan.primitives)


def draw_pushes(rng, strides: int, push_ns: float, push_every: int) -> dict:
    """{stride index: Push} for every ``push_every``-th stride (the K-th, 2K-th, ...): a random
    step of the stride, a random phase in [0, 1), a random world direction.

    Args:
        rng: the trial's numpy Generator.
        strides: how many strides the walk may take.
        push_ns: the impulse (N s); 0 gives no pushes.
        push_every: K (>= 1).
    Returns:
        dict.
    """
    out = {}
    if push_ns <= 0:
        return out
    for k in range(push_every - 1, strides, push_every):
        step, phase, a = int(rng.integers(0, 2)), float(rng.uniform(0, 1)), float(rng.uniform(0, 2 * math.pi))
        out[k] = Push(step, phase, (push_ns * math.cos(a), push_ns * math.sin(a)))
    return out


def trial_walk(spec: WalkerSpec, gaits, plan: Plan, env: Environment, study: RobustnessConfig,
               supervision, trial: int):
    """Trial ``trial`` in full: its plant, pushes (and movers) drawn from (seed, trial), walked
    under the study's policy.

    Args:
        spec: the nominal walker (its plant is replaced by the trial's); gaits: the library's;
        plan, env: the plan (for "horizon", the 0-stride root) and its Environment; study: the
        settings; supervision: the policy's inputs (``Supervision`` for "replan",
        ``policy.navigator.Navigation`` for "horizon", None for open loop); trial: its index.
    Returns:
        Execution (its ``pushes`` the trial's).
    """
    rng = np.random.default_rng([study.seed, trial])
    robot = spec.controller
    e_m, e_l = study.mass_error, study.length_error
    plant = perturbed(robot, e_m, e_l, rng) if e_m or e_l else robot
    longest = len(plan.primitives) if supervision is None else supervision.longest(plan)
    pushes = draw_pushes(rng, longest, study.push_ns, study.push_every)
    if env.movers:  # (drawn last: a static scene's trials are as they were)
        env = env.reseeded(int(rng.integers(0, SEED_MAX + 1)))
    walker = spec.with_plant(plant).build()
    mode = "mujoco" if spec.engine == "mujoco" else "full"
    if supervision is None:
        return run(plan, env, walker, OpenLoop(gaits), pushes, mode)
    return run(plan, env, walker, supervision.policy(gaits), pushes, mode + supervision.mode_suffix)


def _trial_task(spec, gaits, plan, env, study, supervision, trial) -> RobustnessTrial:
    """One trial (a sweep task)."""
    return RobustnessTrial.of(trial_walk(spec, gaits, plan, env, study, supervision, trial))


def _check(plan: Plan, study: RobustnessConfig, supervision):
    study.validate("robustness.")
    if not plan.found:
        raise ConfigError("the plan did not reach the goal; nothing to execute", "plan")
    needs = {"open-loop": type(None), "replan": Supervision, "horizon": Navigation}[study.policy]
    if not isinstance(supervision, needs):
        raise ConfigError(f"policy: {study.policy!r} walks with {needs.__name__} inputs, got "
                          f"{type(supervision).__name__}", "policy", study.policy)
    if isinstance(supervision, Supervision) and not supervision.inputs.spaces:
        raise ConfigError("replan: the supervisor needs at least one space to check its strides in", "replan")


def robustness_studies(spec: WalkerSpec, gaits, studies: list, engine: Engine | None = None, progress: bool = True,
                       desc: str = "robustness") -> list[RobustnessResult]:
    """Many robustness studies as one sweep (every trial of every study a task, so that two workers
    stay busy however the studies' trials differ in length).

    Args:
        spec: the nominal walker; gaits: the library's gaits.
        studies: (plan, env, study, supervision) of each study (as ``robustness_study`` takes them).
        engine: where the trials run; progress: show a progress bar; desc: its text.
    Returns:
        RobustnessResult per study, in order (``wall_s``: the sweep's).
    Raises:
        ConfigError: as ``robustness_study``.
    """
    for plan, _, study, supervision in studies:
        _check(plan, study, supervision)
    t0 = time.perf_counter()
    tasks = [(plan, env, study, sup, i) for plan, env, study, sup in studies for i in range(study.trials)]
    out = (engine or Engine()).map(_trial_task, tasks, shared=(spec, gaits), desc=desc, progress=progress,
                                   unit="trial")
    wall, results, k = time.perf_counter() - t0, [], 0
    for plan, env, study, _ in studies:
        settings = {"seed": study.seed, "mass_error": float(study.mass_error),
                    "length_error": float(study.length_error), "push_ns": float(study.push_ns),
                    "push_every": study.push_every, "strides": len(plan.primitives), "movers": len(env.movers)}
        results.append(RobustnessResult(tuple(out[k:k + study.trials]), study.policy, settings, wall))
        k += study.trials
    return results


def robustness_study(spec: WalkerSpec, gaits, plan: Plan, env: Environment, study: RobustnessConfig,
                     supervision: Supervision | None = None, engine: Engine | None = None,
                     progress: bool = True) -> RobustnessResult:
    """Walk ``plan`` on ``study.trials`` perturbed, pushed plants.

    Args:
        spec: the nominal walker (controller, closed loop, engine, event law).
        gaits: the library's gaits, indexed by primitive.
        plan: a found Plan (for "horizon", the 0-stride root); env: its Environment.
        study: the ``[robustness]`` settings (validated here).
        supervision: the policy's inputs: ``Supervision`` for "replan", ``Navigation`` for
            "horizon" (and only then).
        engine: where the trials run (``sweep.Engine``; default: this process).
        progress: show a progress bar.
    Returns:
        RobustnessResult.
    Raises:
        ConfigError: a bad setting, a plan not found, or a policy without its supervisor.
    """
    return robustness_studies(spec, gaits, [(plan, env, study, supervision)], engine, progress,
                              f"robustness ({study.policy})")[0]


@dataclass(frozen=True)
class RobustnessCurves:
    """Reach rates of the report's robustness figure, per policy.

    push_ns: the push impulses (N s); mass_errors: the mass errors F (fractions); reach_push,
    reach_error: {policy: reach rate at each push / each mass error}; falls_push, falls_error:
    {policy: falls at each point}; settings: the ``[report]`` settings used; wall_s: seconds;
    drawn: (Execution, its first plan) of one pushed, replanned walk, or None.
    """

    push_ns: tuple[float, ...]
    mass_errors: tuple[float, ...]
    reach_push: dict
    reach_error: dict
    falls_push: dict
    falls_error: dict
    settings: dict
    wall_s: float
    drawn: object = None

    def to_dict(self) -> dict:
        """The curves as JSON-friendly data (without the drawn walk)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "drawn"} | {
            "push_ns": list(self.push_ns), "mass_errors": list(self.mass_errors)}


def robustness_curves(spec: WalkerSpec, gaits, runs: dict, env: Environment, report_config, engine=None,
                      progress: bool = True) -> RobustnessCurves:
    """Reach rate against the push impulse and against the model error, for each policy.

    Args:
        spec: the nominal walker; gaits: the library's gaits.
        runs: {policy: (plan, supervision)}: the plan each policy walks and, for "replan", the
            supervisor's ``Supervision`` (None for "open-loop").
        env: the Environment (collisions and the goal are judged in it).
        report_config: the ``ReportConfig`` (points, trials, seed).
        engine: where the trials run (``sweep.Engine``); progress: show progress bars.
    Returns:
        RobustnessCurves.
    """
    c = report_config
    t0 = time.perf_counter()
    points = [(policy, kind, f) for policy in runs for kind, values in (("push", c.push_ns), ("error", c.mass_errors))
              for f in values]
    studies = []
    for policy, kind, f in points:
        mass, length, push = (c.push_mass_error, c.push_length_error, f) if kind == "push" else (
            f, c.length_per_mass * f, 0.0)
        plan, supervision = runs[policy]
        studies.append((plan, env, RobustnessConfig(c.trials, c.seed, mass, length, push, c.push_every, policy),
                        supervision))
    summaries = [r.summary() for r in robustness_studies(spec, gaits, studies, engine, progress,
                                                         "robustness curves")]
    reach = {"push": {}, "error": {}}
    falls = {"push": {}, "error": {}}
    for (policy, kind, _), s in zip(points, summaries):
        reach[kind].setdefault(policy, []).append(s["reach_rate"])
        falls[kind].setdefault(policy, []).append(s["falls"])
    reach_push, reach_error, falls_push, falls_error = reach["push"], reach["error"], falls["push"], falls["error"]
    drawn = None
    if "replan" in runs:
        plan, supervision = runs["replan"]
        settings = RobustnessConfig(max(c.trials, 1), c.seed, c.push_mass_error, c.push_length_error, c.drawn_push_ns,
                                    c.push_every, "replan")
        drawn = (trial_walk(spec, gaits, plan, env, settings, supervision, 0), plan)
    return RobustnessCurves(tuple(c.push_ns), tuple(c.mass_errors), reach_push, reach_error, falls_push,
                            falls_error, c.to_dict(), time.perf_counter() - t0, drawn)
