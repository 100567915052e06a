"""The robustness study: one plan executed on many plants that are not the model, with pushes.

Each trial draws, from its own seed ``(seed, trial)``, a plant (``model.params.perturbed``: body
masses and link lengths within +-F of the model's, inertias scaled consistently) and, every K-th
stride, a horizontal push on the pelvis of F N s at a random phase of a random step of that stride
in a random world direction (``control.full_order.Push``, an instantaneous velocity jump through
the plant's mass matrix). The controller keeps the model's u* and gait surfaces; the plant's own
dynamics, impacts and kinematics run. Policy "open-loop": the plan's primitives, stride by stride,
whatever happens. Policy "replan": a stride-level supervisor (``supervise``) compares the measured
CoM, heading and z after every stride with the current plan's prediction and, beyond the
``[execute] replan_*`` thresholds, plans again from the measured state: first by repairing the
plan (the rest of its primitives replayed through AWAF from the measured pose and z,
``planning.repair``; adopted when it stays free, keeps the dwell and still ends at the goal), else
by a new RRT search over AWAF, in the planner's space and, when that finds nothing (a push can
leave the robot where every stride the planner's margins allow is blocked), in the free space
itself. A z outside the AWAF box B_R is first brought back by walking R1, or the next primitive
whose predicted strides, ``RECOVERY_HORIZON`` of them ahead, can stay in free space
(``recovery_primitive``). When it is still outside after
``MAX_OUTSIDE_BOX`` strides, the plant's own orbit lies outside B_R (a plant that is not the model
has its own fixed points): the supervisor then plans from the point of B_R nearest to z, where the
fits hold, and corrects the error stride by stride like any other; it stops the walk (not a fall,
not reached) only when z stays more than ``MAX_BOX_DISTANCE`` R outside B_R for ``MAX_OUTSIDE_BOX``
strides in a row (a push kicks z that far, but for a stride or two). When no plan is
found at all, the robot takes the stride that can stay clear over that horizon, or keeps
farthest from obstacles, rather than the stale plan's, and plans again after it.
The dwell N_d of Theorem 1 holds across replans: the walk never switches primitive before N_d
strides on one (the recovery on R1 included), and a replan's root carries the primitive being
walked and its run, so neither the repair nor the search switches early.
Trials are tasks of the sweep engine and depend only on their seed, never on the order they run in.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

POLICIES = ("open-loop", "replan")
MAX_STRIDES_FACTOR = 3  # a replanning walk gives up after this many times the first plan's strides
MAX_OUTSIDE_BOX = 3  # strides in a row with z outside B_R after which its orbit counts as settled outside
MAX_BOX_DISTANCE = 2.0  # ... and planned from B_R's nearest point, unless it is more than this many R outside
RECOVERY_PRIMITIVE = 0  # the primitive (R1, straight) that brings a z outside B_R back, dwell permitting
RECOVERY_HORIZON = 3  # strides the recovery stride looks ahead (it, then one primitive held)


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
        all fell), replans (mean per trial), policy and wall_s, plus the settings."""
        t = self.trials
        err = [x.final_error_m for x in t if not x.fell]
        return {"trials": len(t), "reached": sum(x.reached for x in t), "collisions": sum(x.collision for x in t),
                "falls": sum(x.fell for x in t), "reach_rate": sum(x.reached for x in t) / len(t) if t else 0.0,
                "final_error_m": {"mean": float(np.mean(err)) if err else None,
                                  "max": float(np.max(err)) if err else None},
                "replans": float(np.mean([x.replans for x in t])) if t else 0.0, "policy": self.policy,
                "wall_s": self.wall_s} | self.settings


def draw_pushes(rng, strides: int, push_ns: float, push_every: int) -> dict:
    """{stride index: Push} for every ``push_every``-th stride (the K-th, 2K-th, ...): a random
    step of the stride, a random phase in [0, 1), a random world direction.

    Args:
        rng: the trial's numpy Generator.
        strides: the plan's length.
        push_ns: the impulse (N s); 0 gives no pushes.
        push_every: K (>= 1).
    Returns:
        dict.
    """
    from ..control.full_order import Push
    out = {}
    if push_ns <= 0:
        return out
    for k in range(push_every - 1, strides, push_every):
        step, phase, a = int(rng.integers(0, 2)), float(rng.uniform(0, 1)), float(rng.uniform(0, 2 * math.pi))
        out[k] = Push(step, phase, (push_ns * math.cos(a), push_ns * math.sin(a)))
    return out


def _trial_setup(robot, exec_config, plan, mass_error, length_error, push_ns, push_every, seed, trial,
                 feedback=None):
    """Trial ``trial``'s closed loop (its plant drawn from (seed, trial); the event-based law
    ``feedback`` when ``exec_config.event_feedback`` is on) and its pushes."""
    from ..artifacts import content_hash
    from ..control.full_order import FullOrderModel
    from ..model.params import perturbed
    from ..model.robot import BipedModel
    from ..sweep import memo
    rng = np.random.default_rng([seed, trial])
    nominal = memo(("model", content_hash(robot.to_dict())), lambda: BipedModel(robot))
    plant_params = perturbed(robot, mass_error, length_error, rng) if mass_error or length_error else robot
    plant = nominal if plant_params == robot else BipedModel(plant_params)
    fo = FullOrderModel.from_config(plant, exec_config, controller=nominal, feedback=feedback)
    return fo, draw_pushes(rng, MAX_STRIDES_FACTOR * len(plan.primitives), push_ns, push_every)


def _trial_task(robot, gaits, exec_config, plan, env, mass_error, length_error, push_ns, push_every, replan,
                seed, feedback, trial) -> RobustnessTrial:
    """One trial (a sweep task); ``replan`` is None (open loop) or (awaf, spaces, planner_config)."""
    from .execute import execute_full
    fo, pushes = _trial_setup(robot, exec_config, plan, mass_error, length_error, push_ns, push_every, seed, trial,
                              feedback)
    if replan is None:
        ex = execute_full(plan, env, fo, gaits, pushes)
        err = float("nan") if ex.fell else float(np.linalg.norm(ex.executed_xy[-1] - plan.poses[-1, :2]))
        return RobustnessTrial(bool(ex.reached_goal), bool(ex.collision), bool(ex.fell), ex.failure, err, 0)
    return supervise(plan, env, fo, gaits, pushes, exec_config, *replan).trial


def pushed_walk(robot, gaits, exec_config, plan, env, replan, seed: int, trial: int, mass_error: float,
                length_error: float, push_ns: float, push_every: int, feedback=None):
    """Trial ``trial`` of ``robustness_study`` with the replanning supervisor, in full: the same plant
    and pushes (drawn from (seed, trial)), with its path and the plans it made, for drawing.

    Args:
        robot, gaits, exec_config, plan, env: as ``robustness_study``; replan: the supervisor's
            (awaf, spaces, planner_config); seed, trial: the draw; mass_error, length_error,
            push_ns, push_every: the disturbances; feedback: the event-based stride law, if on.
    Returns:
        (SupervisedWalk, {stride: Push}).
    """
    fo, pushes = _trial_setup(robot, exec_config, plan, mass_error, length_error, push_ns, push_every, seed, trial,
                              feedback)
    return supervise(plan, env, fo, gaits, pushes, exec_config, *replan), pushes


@dataclass(frozen=True)
class SupervisedWalk:
    """A walk under the replanning supervisor.

    trial: its RobustnessTrial; path: (n, 2) the executed CoM (m, world); stride_xy: (m+1, 2) the
    CoM at each stride's end (the first row: the start); drift_m: (m,) distance of each stride's end
    from the prediction of the plan it followed; replans: [(stride index, Plan)] of the plans found;
    primitives: (m,) the primitive walked on each stride; replan_s: the wall time of each replan (s);
    repaired: how many replans were answered by repairing the plan (``planning.repair``) rather
    than by a new search.
    """

    trial: RobustnessTrial
    path: np.ndarray
    stride_xy: np.ndarray
    drift_m: np.ndarray
    replans: list
    primitives: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    replan_s: tuple = ()
    repaired: int = 0

    def execution(self, plan, mode: str):
        """The walk as an ``experiments.execute.Execution`` (``execute --replan``'s record).

        Args:
            plan: the first plan (its CoM points are the planned ones); mode: the Execution's mode.
        Returns:
            Execution.
        """
        from .execute import Execution
        t = self.trial
        return Execution(mode, len(self.drift_m), plan.poses[:, :2], self.stride_xy, self.path, self.drift_m,
                         t.collision, t.reached, t.fell, t.failure)


def supervise(plan, env, fo, gaits, pushes, exec_config, awaf, spaces, planner_config) -> SupervisedWalk:
    """Walk ``plan`` on ``fo`` with the stride-level replanning supervisor.

    Args:
        plan: the first plan; env: the Environment (collisions, goal); fo: the closed loop
            (``FullOrderModel``, or anything with its ``model``, ``initial_state`` and ``stride``,
            such as ``experiments.mujoco_execute.MujocoWalker``).
        gaits: the library's gaits; pushes: {stride: Push} over the whole walk.
        exec_config: the thresholds ``replan_position_m``, ``replan_heading_rad``, ``replan_z``,
            and ``replan_restarts``, how many searches' worth of iterations a replan may run.
        awaf: the AWAF action model.
        spaces: where replans and recoveries are checked, in order of preference: ``env`` with
            its obstacles inflated by less and less (the supervisor's margins, then the gaits'
            sway alone, then the robot radius alone, ``env`` itself); empty: no stride is checked
            and no replan searched.
        planner_config: the PlannerConfig of the replans (with the certificate's dwell; its
            max_iter bounds each search).
    Returns:
        SupervisedWalk (its trial's final_error_m against the last plan's predicted final CoM).
    """
    from ..errors import GaitFailure
    from ..planning.repair import repair_plan
    from ..planning.rrt import plan as rrt_plan
    cur, i, replans, failure, found = plan, 0, 0, "", []
    dwell, walked, run, replan_s, repaired = planner_config.dwell, [], 0, [], 0  # run: strides on walked[-1]
    state = fo.initial_state(gaits[int(plan.primitives[0])], plan.z[0], tuple(plan.poses[0]))
    path = [plan.poses[0, :2].copy()]
    xy = plan.poses[0, :2].copy()
    ends, drift = [xy.copy()], []
    goal = np.array(env.goal)
    budget = MAX_STRIDES_FACTOR * len(plan.primitives)
    fell, outside, far, pose = False, 0, 0, np.array(plan.poses[0], float)
    stale = False  # the last replan found no plan: the plan followed leads where the robot is not
    far_r = MAX_BOX_DISTANCE * awaf.box.radius
    for k in range(budget):
        back_in_box = awaf.box.contains(state.z[None, :])[0]
        outside = 0 if back_in_box else outside + 1
        far = far + 1 if _box_distance(awaf.box, state.z) > far_r else 0  # a push's kick is transient
        settled = outside > MAX_OUTSIDE_BOX  # z did not come back: the plant's own orbit lies outside B_R
        if far > MAX_OUTSIDE_BOX:
            failure = (f"supervisor: z = {np.round(state.z, 4).tolist()} stayed more than {MAX_BOX_DISTANCE:g} R = "
                       f"{far_r:g} outside B_R for {MAX_OUTSIDE_BOX} strides; stopped")
            break
        planned = int(cur.primitives[i]) if i < len(cur.primitives) else RECOVERY_PRIMITIVE
        if walked and run < dwell:
            p = walked[-1]  # the dwell time: no switch before N_d strides on a primitive
        elif (back_in_box or settled) and not stale:
            p = planned
        else:  # z outside B_R, or no plan from here: the stride that stays clear, then plan again
            order = [RECOVERY_PRIMITIVE, planned] + list(range(len(gaits)))
            p = recovery_primitive(awaf, spaces, state.z, pose, list(dict.fromkeys(order)))
        try:
            o = fo.stride(gaits[p], state, pushes.get(k))
        except GaitFailure as exc:
            failure, fell = str(exc), True
            break
        run = run + 1 if walked and p == walked[-1] else 1
        walked.append(p)
        state, i = o.state, i + 1
        path.extend(o.com_path(fo.model)[:, :2])
        xy = o.com_end[:2].copy()
        pred = cur.poses[min(i, len(cur.poses) - 1)]
        ends.append(xy.copy())
        drift.append(float(np.hypot(*(xy - pred[:2]))))
        if np.hypot(*(xy - goal)) <= env.tolerance:
            break
        pose = np.array([xy[0], xy[1], o.heading_end])
        zp = cur.z[min(i, len(cur.z) - 1)]
        dh = (pose[2] - pred[2] + np.pi) % (2 * np.pi) - np.pi
        off = (stale or drift[-1] > exec_config.replan_position_m or abs(dh) > exec_config.replan_heading_rad
               or np.max(np.abs(o.z_next - zp)) > exec_config.replan_z or i >= len(cur.primitives))
        plannable = awaf.box.contains(o.z_next[None, :])[0] or (
            outside + 1 > MAX_OUTSIDE_BOX and _box_distance(awaf.box, o.z_next) <= far_r)
        if not off or not plannable:
            continue  # on track, or z first has to come back into B_R (walking R1)
        t_re = time.perf_counter()  # (a z settled outside B_R is planned from B_R's nearest point)
        new, was_repair = _replan(spaces, xy, pose[2], awaf, _into_box(awaf.box, o.z_next), cur.primitives[i:],
                                  dwell, p, run, planner_config, repair_plan, rrt_plan, exec_config.replan_restarts)
        if new is None:  # the CoM is inside an obstacle's clearance: no plan from there
            stale = True  # the next stride is the one that keeps farthest from obstacles
            continue
        replan_s.append(time.perf_counter() - t_re)
        replans += 1
        repaired += was_repair
        stale = not new.found
        if new.found:
            cur, i = new, 0
            found.append((k + 1, new))
    path = np.array(path)
    collision = bool(len(path) > 1 and not np.all(env.segments_free(path[:-1], path[1:])))
    reached = bool(not failure and np.hypot(*(xy - goal)) <= env.tolerance)
    err = float("nan") if fell else float(np.linalg.norm(xy - cur.poses[-1, :2]))
    return SupervisedWalk(RobustnessTrial(reached, collision, fell, failure, err, replans), path,
                          np.array(ends), np.array(drift), found, np.array(walked, dtype=np.int64),
                          tuple(replan_s), repaired)


def _into_box(box, z) -> np.ndarray:
    """The point of B_R nearest to z, (2,) or (n, 2) (z itself inside), rad/s."""
    c, R = np.asarray(box.center, float), box.radius
    return np.clip(np.asarray(z, float), c - R, c + R)


def _box_distance(box, z) -> float:
    """How far z lies outside B_R (max-norm, rad/s; 0 inside)."""
    return float(np.max(np.abs(np.asarray(z, float) - _into_box(box, z))))


def _replan(spaces, xy, heading, awaf, z, rest, dwell, prim, run, planner_config, repair_plan, rrt_plan,
            restarts: int):
    """A plan from the measured CoM ``xy``, heading (rad) and z: the repaired rest of the plan, else
    an RRT search, in the first of ``spaces`` (obstacles inflated by the supervisor's margins) and,
    when the CoM is already inside its margins or the search's tree runs out of strides there (a
    push can leave the robot where every stride the margins allow is blocked), in the next, down to
    the free space itself. A search that uses up its ``planner_config.max_iter`` iterations is
    restarted with the next seed (an RRT's iteration count is heavy-tailed, and a fresh short
    search ends the tail sooner than one long search does); all searches of a replan together run
    at most ``restarts`` x max_iter iterations, which bounds its wall time.

    Returns:
        (plan, repaired): the plan (``found`` False when no search finds one; None when the CoM is
        not in any of the spaces) and whether it is a repair.
    """
    from ..schema import SEED_MAX
    new, budget, j = None, restarts * planner_config.max_iter, 0
    for space in spaces:
        try:
            start = dataclasses.replace(space, start=(float(xy[0]), float(xy[1])), heading_deg=math.degrees(heading))
        except ConfigError:
            continue
        rep = repair_plan(start, awaf, z, rest, dwell, prim, run, planner_config)
        if rep is not None:
            return rep, True
        while budget > 0:
            cfg = dataclasses.replace(planner_config, seed=(planner_config.seed + j) % (SEED_MAX + 1),
                                      max_iter=min(planner_config.max_iter, budget))
            new, j = rrt_plan(start, awaf, z, cfg, root_primitive=prim, root_run=run), j + 1
            if new.found:
                return new, False
            budget -= new.iterations
            if new.iterations < cfg.max_iter:
                break  # the tree ran out of strides: none is free here from this state
    return new, False


def recovery_primitive(awaf, spaces, z, pose, candidates) -> int:
    """The stride to take when the plan cannot be followed (z outside B_R, or no plan found from
    here), chosen by looking ``RECOVERY_HORIZON`` strides ahead: each candidate p is followed by
    each candidate q held for the rest of the horizon, predicted by AWAF from the point of B_R
    nearest to z (outside the box there is no fit; the arcs change slowly with z). The first of
    ``candidates`` with a sequence that stays free in the first of ``spaces`` where any does; when
    none does, the one whose best sequence keeps farthest from the obstacles
    (``Environment.segments_clearance`` in the last space, the least over the sequence's strides).
    A one-stride look-ahead walks a pushed robot straight into a corner it cannot turn out of.

    Args:
        awaf: the AWAF action model (its box and batch).
        spaces: Environments in order of preference (the planner's, with inflated obstacles, then
            the free space itself); empty: no check.
        z: the measured reduced state (rad/s); pose: the measured (X, Y, Theta).
        candidates: primitive indices in order of preference.
    Returns:
        A primitive index.
    """
    from ..arc import advance
    if not spaces:
        return int(candidates[0])
    cand = np.asarray(candidates, dtype=np.int64)
    first, held = np.repeat(cand, len(cand)), np.tile(cand, len(cand))  # sequence i: first[i], then held[i]
    poses = [np.repeat(np.asarray(pose, float)[None, :], len(first), axis=0)]
    zs = np.repeat(_into_box(awaf.box, z)[None, :], len(first), axis=0)
    ok = np.ones(len(first), bool)
    for h in range(RECOVERY_HORIZON):
        walked, nxt_pose, nxt_z = first if h == 0 else held, poses[-1].copy(), zs.copy()
        for prim in np.unique(walked):
            rows = np.flatnonzero(walked == prim)
            arc = awaf.batch(int(prim), zs[rows])
            good = np.asarray(arc.ok, bool)
            ok[rows] &= good
            nxt_pose[rows] = advance(poses[-1][rows], arc)
            nxt_z[rows] = np.where(good[:, None], arc.z_next, zs[rows])
        nxt_pose[~ok] = poses[-1][~ok]
        poses.append(nxt_pose)
        zs = _into_box(awaf.box, nxt_z)
    if not ok.any():
        return int(candidates[0])
    seg = [(poses[h][:, :2], poses[h + 1][:, :2]) for h in range(RECOVERY_HORIZON)]
    for space in spaces:
        free = ok.copy()
        for a, b in seg:
            free &= space.segments_free(a, b)
        for p in cand:
            if free[first == p].any():
                return int(p)
    # nothing stays free (a push has left the robot heading into an obstacle): the stride whose
    # best continuation keeps farthest from obstacles and walls in the free space itself
    room = np.min([spaces[-1].segments_clearance(a, b) for a, b in seg], axis=0)
    room[~ok] = -np.inf
    return int(first[int(np.argmax(room))])


def robustness_study(robot, gaits, exec_config, plan, env, trials: int, seed: int, mass_error: float = 0.0,
                     length_error: float = 0.0, push_ns: float = 0.0, push_every: int = 8,
                     policy: str = "open-loop", engine=None, progress: bool = True,
                     replan: tuple | None = None, feedback=None) -> RobustnessResult:
    """Execute ``plan`` on ``trials`` perturbed, pushed plants.

    Args:
        robot: the model's RobotParams (the controller's).
        gaits: the library's gaits, indexed by primitive.
        exec_config: the ``ExecConfig`` of the closed loop.
        plan: a found Plan; env: its Environment.
        trials: how many (>= 1); seed: the study's seed (trial i uses (seed, i)).
        mass_error, length_error: F of the plant draws (fractions in [0, 1)).
        push_ns: the push impulse (N s, >= 0); push_every: K, strides between pushes (>= 1).
        policy: "open-loop" or "replan".
        engine: where the trials run (``sweep.Engine``; default: this process).
        progress: show a progress bar.
        replan: for "replan", (awaf, spaces, planner_config) of ``supervise``.
        feedback: the event-based stride law (``control.event_feedback``) when
            ``exec_config.event_feedback`` is on.
    Returns:
        RobustnessResult.
    Raises:
        ConfigError: a bad setting.
    """
    from ..schema import SEED_MAX
    from ..sweep import Engine

    def bad(name, v, expected):
        return ConfigError(f"{name}: expected {expected}, got {v!r}", name, v)

    def is_int(v):
        return not isinstance(v, bool) and isinstance(v, (int, np.integer))

    def is_num(v):
        return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
    if not is_int(trials) or not 1 <= trials <= 1_000_000:
        raise bad("trials", trials, "an integer in 1..1000000")
    if not is_int(seed) or not 0 <= seed <= SEED_MAX:
        raise bad("seed", seed, f"an integer in 0..{SEED_MAX}")
    for name, v in (("mass_error", mass_error), ("length_error", length_error)):
        if not is_num(v) or not 0 <= v < 0.5:
            raise bad(name, v, "a fraction in [0, 0.5)")
    if not is_num(push_ns) or not 0 <= push_ns <= 1000:
        raise bad("push_ns", push_ns, "an impulse in 0..1000 N s")
    if not is_int(push_every) or not 1 <= push_every <= 1_000_000:
        raise bad("push_every", push_every, "an integer >= 1")
    if policy not in POLICIES:
        raise bad("policy", policy, f"one of {POLICIES}")
    if not plan.found:
        raise ConfigError("the plan did not reach the goal; nothing to execute", "plan")
    if (policy == "replan") != (replan is not None):
        raise ConfigError("policy: 'replan' needs the supervisor's (awaf, spaces, planner_config), and only "
                          "it", "policy", policy)
    if replan is not None and not replan[1]:
        raise ConfigError("replan: the supervisor needs at least one space to check its strides in", "replan")
    t0 = time.perf_counter()
    out = (engine or Engine()).map(
        _trial_task, [(i,) for i in range(trials)],
        shared=(robot, gaits, exec_config, plan, env, float(mass_error), float(length_error), float(push_ns),
                int(push_every), replan, int(seed), feedback), desc=f"robustness ({policy})", progress=progress, unit="trial")
    settings = {"seed": int(seed), "mass_error": float(mass_error), "length_error": float(length_error),
                "push_ns": float(push_ns), "push_every": int(push_every), "strides": len(plan.primitives)}
    return RobustnessResult(tuple(out), policy, settings, time.perf_counter() - t0)


@dataclass(frozen=True)
class RobustnessCurves:
    """Reach rates of the report's robustness figure, per policy.

    push_ns: the push impulses (N s); mass_errors: the mass errors F (fractions); reach_push,
    reach_error: {policy: reach rate at each push / each mass error}; falls_push, falls_error:
    {policy: falls at each point}; settings: the ``[report]`` settings used; wall_s: seconds.
    """

    push_ns: tuple[float, ...]
    mass_errors: tuple[float, ...]
    reach_push: dict
    reach_error: dict
    falls_push: dict
    falls_error: dict
    settings: dict
    wall_s: float
    drawn: object = None  # (SupervisedWalk, pushes, its first plan) of one pushed, replanned walk, or None

    def to_dict(self) -> dict:
        """The curves as JSON-friendly data (without the drawn walk)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "drawn"} | {
            "push_ns": list(self.push_ns), "mass_errors": list(self.mass_errors)}


def robustness_curves(robot, gaits, exec_config, runs: dict, env, report_config, engine=None,
                      progress: bool = True, feedback=None) -> RobustnessCurves:
    """Reach rate against the push impulse and against the model error, for each policy.

    Args:
        robot: the model's RobotParams; gaits: the library's gaits; exec_config: the ``ExecConfig``.
        runs: {policy: (plan, replan)}: the plan each policy executes and, for "replan", the
            supervisor's (awaf, spaces, planner_config) (None for "open-loop").
        env: the Environment (collisions and the goal are judged in it).
        report_config: the ``ReportConfig`` (points, trials, seed).
        engine: where the trials run (``sweep.Engine``); progress: show progress bars.
        feedback: the event-based stride law, when ``exec_config.event_feedback`` is on.
    Returns:
        RobustnessCurves.
    """
    c = report_config
    t0 = time.perf_counter()
    reach_push, reach_error, falls_push, falls_error = {}, {}, {}, {}
    for policy, (plan, replan) in runs.items():
        def study(mass, length, push):
            return robustness_study(robot, gaits, exec_config, plan, env, c.trials, c.seed, mass, length, push,
                                    c.push_every, policy, engine, progress, replan, feedback).summary()
        pushed = [study(c.push_mass_error, c.push_length_error, f) for f in c.push_ns]
        erred = [study(f, c.length_per_mass * f, 0.0) for f in c.mass_errors]
        reach_push[policy], falls_push[policy] = [s["reach_rate"] for s in pushed], [s["falls"] for s in pushed]
        reach_error[policy], falls_error[policy] = [s["reach_rate"] for s in erred], [s["falls"] for s in erred]
    drawn = None
    if "replan" in runs:
        plan, replan = runs["replan"]
        drawn = (*pushed_walk(robot, gaits, exec_config, plan, env, replan, c.seed, 0, c.push_mass_error,
                              c.push_length_error, c.drawn_push_ns, c.push_every, feedback), plan)
    return RobustnessCurves(tuple(c.push_ns), tuple(c.mass_errors), reach_push, reach_error, falls_push,
                            falls_error, c.to_dict(), time.perf_counter() - t0, drawn)
