"""The robustness study: perturbed plants, seeded pushes, open loop against the replanning
supervisor, and bad input."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from driftless.config import RunConfig
from driftless.errors import ConfigError
from driftless.experiments.robustness import RobustnessConfig, draw_pushes, robustness_study, trial_walk
from driftless.model.params import RobotParams, perturbed
from driftless.pipeline import Pipeline
from driftless.planning import load_environment
from driftless.policy import ReplanningSupervisor, SupervisorConfig, SupervisorInputs, run

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def setup():
    pipe = Pipeline(RunConfig(), progress=False)
    env = load_environment(ROOT / "environments" / "fig5.toml")
    plan = pipe.plan(env, "awaf")
    return pipe, env, plan, pipe.supervision(env)


def test_supervisor_spaces_narrow_down_to_the_free_space(setup):
    """The supervisor checks its strides first with the obstacles inflated by the sway margin, the
    replanning threshold and the clearance, then by the sway margin alone, then in ``env`` itself;
    ``[supervisor] replan_clearance_m`` widens only the first. Its searches keep the certificate's
    dwell and draw the goal with ``replan_goal_bias``; the first plan's planner does not."""
    pipe, env, _, sup = setup
    spaces, pc, sv = sup.inputs.spaces, sup.inputs.planner, pipe.cfg.supervisor
    assert sup.config == sv
    assert pc.goal_bias == sv.replan_goal_bias > 0 == pipe.cfg.planner.goal_bias and pc.dwell == pipe.dwell
    assert pc.max_iter == min(sv.replan_max_iter, pipe.cfg.planner.max_iter)
    radii = [s.robot_radius for s in spaces]
    assert radii == pytest.approx([env.robot_radius + pipe.sway_margin + sv.replan_position_m + sv.replan_clearance_m,
                                   env.robot_radius + pipe.sway_margin, env.robot_radius])
    assert spaces[-1] is env
    wider = pipe.with_config(supervisor={"replan_clearance_m": 0.1}).supervision(env).inputs.spaces
    assert [s.robot_radius for s in wider] == pytest.approx([radii[0] + 0.1] + radii[1:])


def _study(setup, **kw):
    pipe, env, plan, supervision = setup
    study = RobustnessConfig(**(dict(trials=1, seed=0) | kw))
    return robustness_study(pipe.walker_spec(), pipe.library.gaits, plan, env, study,
                            supervision if study.policy == "replan" else None, progress=False)


def test_perturbed_plants_stay_in_their_bands_and_scale_inertias():
    r = RobotParams()
    for seed in range(5):
        p = perturbed(r, 0.05, 0.02, np.random.default_rng(seed))
        a = p.femur_mass / r.femur_mass
        b = p.femur_length / r.femur_length
        assert 0.95 <= a <= 1.05 and 0.98 <= b <= 1.02
        assert np.allclose(np.array(p.femur_inertia) / np.array(r.femur_inertia), a * b * b)
        assert 0.98 <= p.hip_width / r.hip_width <= 1.02 and p.femur_com_fraction == r.femur_com_fraction
    assert perturbed(r, 0.05, 0.02, np.random.default_rng(3)) == perturbed(r, 0.05, 0.02, np.random.default_rng(3))
    assert perturbed(r, 0.0, 0.0, np.random.default_rng(0)) == r
    for bad in (-0.1, 1.0, float("nan"), True):
        with pytest.raises(ConfigError):
            perturbed(r, bad, 0.0, np.random.default_rng(0))


def test_pushes_every_kth_stride_with_the_given_impulse():
    p = draw_pushes(np.random.default_rng(0), 30, 3.0, 8)
    assert sorted(p) == [7, 15, 23] and all(math.isclose(math.hypot(*x.impulse), 3.0) for x in p.values())
    assert all(x.step in (0, 1) and 0 <= x.phase < 1 for x in p.values())
    assert draw_pushes(np.random.default_rng(0), 30, 0.0, 8) == {}


def test_the_nominal_plant_reaches_with_the_plans_own_accuracy(setup):
    """No model error and no push: the open-loop walk is the plan's execution (drift < 1 um)."""
    s = _study(setup, trials=2).summary()
    assert s["reached"] == 2 and s["collisions"] == 0 and s["falls"] == 0 and s["reach_rate"] == 1.0
    assert s["final_error_m"]["max"] < 1e-6 and s["replans"] == 0.0


def test_replanning_recovers_what_the_open_loop_loses(setup):
    """A plant 5 % / 2 % off the model: the open-loop walk misses the goal by metres; the supervisor
    replans from the measured state and reaches it, ending near its last plan's prediction."""
    kw = dict(mass_error=0.05, length_error=0.02)
    open_loop = _study(setup, **kw).summary()
    assert open_loop["reached"] == 0 and open_loop["final_error_m"]["max"] > 0.5
    closed = _study(setup, policy="replan", **kw).summary()
    assert closed["reached"] == 1 and closed["collisions"] == 0 and closed["falls"] == 0
    assert closed["replans"] >= 1 and closed["final_error_m"]["max"] < 0.2


def test_trials_depend_only_on_their_seed(setup):
    a = _study(setup, trials=2, seed=4, push_ns=1.0, push_every=10)
    b = _study(setup, trials=2, seed=4, push_ns=1.0, push_every=10)
    assert a.trials == b.trials


@pytest.mark.parametrize("kw", [dict(trials=0), dict(seed=-1), dict(mass_error=0.6), dict(length_error=-0.1),
                                dict(push_ns=float("inf")), dict(push_every=0), dict(policy="closed")])
def test_bad_settings_are_config_errors(setup, kw):
    with pytest.raises(ConfigError):
        _study(setup, **kw)


def test_the_summary_lists_each_fall_with_its_trial_and_failure():
    from driftless.experiments.robustness import RobustnessResult, RobustnessTrial
    t = (RobustnessTrial(True, False, False, "", 0.01, 3),
         RobustnessTrial(False, False, True, "friction: x", float("nan"), 2),
         RobustnessTrial(False, True, False, "", 0.2, 1))
    s = RobustnessResult(t, "replan", {}, 1.0).summary()
    assert s["falls"] == 1 and s["falls_at"] == [{"trial": 1, "failure": "friction: x"}]
    assert s["final_error_m"]["max"] == 0.2  # the fallen trial's NaN is left out


def test_cli_robustness_json_keys():
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "robustness", "--env", "environments/fig5.toml",
                        "--trials", "1", "--seed", "0", "--json", "--quiet"], capture_output=True, text=True,
                       timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"trials", "reached", "collisions", "falls", "reach_rate", "final_error_m", "replans", "policy",
            "wall_s", "falls_at"} <= set(d)
    assert set(d["final_error_m"]) == {"mean", "max"} and d["policy"] == "open-loop"


@pytest.mark.parametrize("argv", [["--trials", "0"], ["--trials", "1", "--mass-error", "0.7"],
                                  ["--trials", "1", "--push-every", "0"], ["--trials", "1", "--policy", "bogus"],
                                  ["--trials", "1", "--env", "missing.toml"]])
def test_cli_robustness_bad_input_exits_2(argv):
    base = ["--env", "environments/fig5.toml", "--seed", "0"]
    if "--env" in argv:
        base = ["--seed", "0"]
    r = subprocess.run([sys.executable, "-m", "driftless.cli", "robustness", "--quiet", *base, *argv],
                       capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.strip(), r.stderr


SV = SupervisorConfig()


def _stub_walk(z_after, primitives, config=SV):
    """The supervisor on a stand-in walker that walks 0.5 m east per stride whatever the gait, with
    z_after(n) after its n-th stride, towards a goal out of reach, with no stride checks and
    B_R = the 0.05 box about 0. Returns (Execution, the gaits' names walked)."""
    from types import SimpleNamespace

    from driftless.planning.rrt import PlannerConfig
    walked = []

    class Walker:
        supports = frozenset()

        def reset(self, gait, z, pose):
            self.state = SimpleNamespace(z=z_after(0))

        def stride(self, gait, push):
            walked.append(gait.name)
            n = len(walked)
            self.state = SimpleNamespace(z=z_after(n))
            return SimpleNamespace(state=self.state, z_next=z_after(n), com_end=np.array([0.5 * n, 0.0, 0.8]),
                                   heading_end=0.0, duration=1.0, records=(), com_path=np.array([[0.5 * n, 0.0, 0.8]]))
    m = len(primitives)
    plan = SimpleNamespace(primitives=np.asarray(primitives), z=np.zeros((m + 1, 2)),
                           poses=np.column_stack([0.5 * np.arange(m + 1), np.zeros(m + 1), np.zeros(m + 1)]))
    env = SimpleNamespace(goal=(1000.0, 0.0), tolerance=0.5, movers=(), segments_free=lambda a, b: np.ones(len(a), bool))
    awaf = SimpleNamespace(box=SimpleNamespace(contains=lambda z: np.max(np.abs(z), axis=1) <= 0.05,
                                               center=(0.0, 0.0), radius=0.05))
    gaits = [SimpleNamespace(name=n) for n in ("R1", "R2", "R3")]
    policy = ReplanningSupervisor(gaits, SupervisorInputs(awaf, (), PlannerConfig()), config)
    return run(plan, env, Walker(), policy), walked


def test_supervisor_stops_when_z_stays_outside_the_box():
    """A plant whose z never comes back into B_R and lies far (more than max_box_distance R) outside it: the
    supervisor walks the recovery primitive for max_outside_box strides, then stops (a stated
    failure, not a fall), instead of walking blind for the whole budget."""
    walk, walked = _stub_walk(lambda n: np.array([9.0, 9.0]), [1, 2, 1] * 10)
    assert walked == ["R1"] * SV.max_outside_box  # only the primitive that brings z back
    assert not walk.fell and not walk.reached_goal and "outside B_R" in walk.failure
    assert walk.strides == SV.max_outside_box
    walk, walked = _stub_walk(lambda n: np.array([9.0, 9.0]), [1, 2, 1] * 10,
                              SupervisorConfig(max_outside_box=5, recovery_primitive="R3"))
    assert walked == ["R3"] * 5  # the settings are what the supervisor reads


def test_supervisor_walks_on_when_a_push_kicks_z_far_out_for_a_few_strides():
    """A plant whose orbit lies just outside B_R (0.4 R), kicked 180 R away by a push for
    max_outside_box strides: the kick is transient, so the supervisor walks on (R1 meanwhile)
    rather than stopping as for an orbit that settles far outside."""
    n_out = SV.max_outside_box
    kicked = lambda n: np.array([9.0, 9.0]) if 8 <= n < 8 + n_out else np.array([0.07, 0.0])  # noqa: E731
    walk, walked = _stub_walk(kicked, [1, 2] * 10)
    assert walk.failure == "" and not walk.fell
    assert walked[8:8 + n_out] == ["R1"] * n_out  # kicked out: R1 brings it back
    assert len(walked) == SV.max_strides_factor * 20  # walked on (the goal is out of reach)


def test_a_recovery_primitive_the_library_lacks_is_refused():
    from types import SimpleNamespace
    with pytest.raises(ConfigError, match="recovery_primitive"):
        ReplanningSupervisor([SimpleNamespace(name="R1")], None, SupervisorConfig(recovery_primitive="R7"))


def _wall_env():
    from driftless.planning.environment import Environment
    return Environment.from_dict({
        "name": "wall", "bounds": [-10.0, 10.0, -10.0, 10.0], "robot_radius": 0.3,
        "start": {"x": -8.0, "y": 0.0, "heading_deg": 0.0}, "goal": {"x": 8.0, "y": 0.0, "tolerance": 0.5},
        "obstacles": [{"type": "polygon", "points": [[-4.1, -5.0], [-3.9, -5.0], [-3.9, 5.0], [-4.1, 5.0]]}]})


def _arcs(step_m, turn_deg):
    """A stand-in AWAF: primitive p walks a circular arc of chord ``step_m`` that turns the heading
    by turn_deg[p] (the chord leaves at half that angle), whatever z."""
    from types import SimpleNamespace

    from driftless.arc import ArcBatch

    def batch(p, z):
        n = len(z)
        turn = math.radians(turn_deg[p])
        return ArcBatch(np.asarray(z, float), np.full(n, turn), np.full(n, step_m), np.full(n, turn / 2),
                        np.ones(n, bool))
    return SimpleNamespace(box=SimpleNamespace(center=(0.0, 0.0), radius=0.05), batch=batch)


def test_recovery_looks_ahead_past_a_stride_that_leads_into_a_corner():
    """1.2 m from a wall, heading at it, 0.5 m strides: straight on is free for one stride but then
    nothing turns away in time; turning left now keeps 0.55 m clear (free with a 0.2 m margin).
    The supervisor turns now; with no space to check it takes the first candidate."""
    from driftless.policy.recovery import recovery_primitive
    env = _wall_env()
    spaces = (env.inflated_by(0.2, "test"), env)
    awaf = _arcs(0.5, {0: 0.0, 1: 45.0, 2: -45.0})
    pose = np.array([-5.3, 0.0, 0.0])
    h = SV.recovery_horizon
    assert h >= 2
    assert env.segments_free(pose[None, :2], np.array([[-4.8, 0.0]]))[0]  # straight on: free for one stride
    assert recovery_primitive(awaf, spaces, np.zeros(2), pose, [0, 1, 2], h) == 1
    assert recovery_primitive(awaf, spaces, np.zeros(2), pose, [0, 2, 1], h) == 2  # right is as good: preference
    assert recovery_primitive(awaf, (), np.zeros(2), pose, [0, 1, 2], h) == 0  # no space: no check
    assert recovery_primitive(awaf, spaces, np.zeros(2), pose, [0, 1, 2], 1) == 0  # one stride ahead: straight on


def test_recovery_takes_the_stride_that_keeps_farthest_when_none_is_free():
    """0.35 m from the wall, heading at it, 0.3 m strides: no sequence stays outside the 0.3 m
    robot radius. A sharp left turn gets least close (0.09 m from the wall), closer than straight
    on (0.05 m) or a gentle right turn; the supervisor takes it, not the first candidate."""
    from driftless.policy.recovery import recovery_primitive
    env = _wall_env()
    awaf = _arcs(0.3, {0: 0.0, 1: 60.0, 2: -20.0})
    pose = np.array([-4.45, 0.0, 0.0])
    h = SV.recovery_horizon
    assert recovery_primitive(awaf, (env.inflated_by(0.2, "test"), env), np.zeros(2), pose, [0, 1, 2], h) == 1
    awaf = _arcs(0.3, {0: 0.0, 1: 20.0, 2: -60.0})  # mirrored: the sharp turn is now the right one
    assert recovery_primitive(awaf, (env.inflated_by(0.2, "test"), env), np.zeros(2), pose, [0, 1, 2], h) == 2


def test_replan_falls_back_to_the_free_space_when_the_margins_leave_no_plan(monkeypatch):
    """A push can leave the robot where every stride the planner's margins allow is blocked (the
    search's tree runs out of strides): the search then runs in the next space, down to the free
    space itself. A search that uses up its iterations restarts with the next seed, within one
    budget of restarts x max_iter iterations for the whole replan. A CoM inside every space's
    margins gives no plan."""
    from types import SimpleNamespace

    from driftless.planning.rrt import PlannerConfig
    from driftless.policy import replan as module
    env = _wall_env()
    wide = env.inflated_by(0.3, "test")
    calls, pc = [], PlannerConfig(seed=7, max_iter=100)
    world = {}

    def rrt(start, awaf, z, cfg, root_primitive, root_run):
        calls.append((round(start.robot_radius, 6), cfg.seed, cfg.max_iter))
        found, used = world["search"](start, cfg)
        return SimpleNamespace(found=found, iterations=used)

    def replan(xy, repair=lambda *a: None, restarts=3):
        calls.clear()
        monkeypatch.setattr(module, "repair_plan", repair)
        monkeypatch.setattr(module, "rrt_plan", rrt)
        return module.replan((wide, env), xy, 0.0, None, np.zeros(2), [0], 1, 0, 1, pc, restarts)
    world["search"] = lambda start, cfg: (start.robot_radius < 0.5, 5)  # the wide tree dies in 5 iterations
    new, repaired = replan((-5.0, 0.0))
    assert new.found and not repaired and calls == [(0.6, 7, 100), (0.3, 8, 100)]
    world["search"] = lambda start, cfg: (cfg.seed == 9, cfg.max_iter)  # hard: found on the second restart
    new, _ = replan((-5.0, 0.0))
    assert new.found and calls == [(0.6, 7, 100), (0.6, 8, 100), (0.6, 9, 100)]
    world["search"] = lambda start, cfg: (False, min(cfg.max_iter, 60 if start.robot_radius > 0.5 else 1000))
    new, _ = replan((-5.0, 0.0), restarts=2)  # 60 in the wide space, then the free space gets the 140 left
    assert not new.found and calls == [(0.6, 7, 100), (0.3, 8, 100), (0.3, 9, 40)]
    world["search"] = lambda start, cfg: (start.robot_radius < 0.5, 5)
    new, _ = replan((-4.5, 0.0), restarts=1)
    assert calls == [(0.3, 7, 100)] and new.found  # inside the wide margin: the free space only
    new, _ = replan((-4.3, 0.0))
    assert new is None and calls == []  # inside the robot radius itself: nothing to plan from
    new, repaired = replan((-5.0, 0.0), repair=lambda *a: SimpleNamespace(found=True))
    assert repaired and new.found and calls == []


def test_a_plant_whose_orbit_lies_just_outside_the_box_is_planned_from_the_box(setup):
    """The model's own z* lies half a radius outside a shifted B_R: after max_outside_box strides
    the supervisor plans from B_R's nearest point and walks on to the goal, instead of stopping."""
    from driftless.arcs.box import Box
    pipe, env, plan, sup = setup
    awaf, spaces, pc = sup.inputs.awaf, sup.inputs.spaces, sup.inputs.planner
    R = awaf.box.radius
    z = np.asarray(pipe.fixed_points[0])

    class Shifted:  # the same fits, judged against a box that the walk's z never enters
        box = Box((float(z[0]) + 1.5 * R, float(z[1])), R)

        def __getattr__(self, name):
            return getattr(awaf, name)
    shifted = Shifted()
    assert not shifted.box.contains(z[None, :])[0] and awaf.box.contains(z[None, :])[0]
    policy = ReplanningSupervisor(pipe.library.gaits, SupervisorInputs(shifted, spaces, pc), SV)
    walk = run(plan, env, pipe.walker_spec().build(), policy)
    assert walk.reached_goal and not walk.fell and walk.replan_count > 0, walk.failure
    assert len(walk.primitives) > SV.max_outside_box


def test_drawn_walk_is_the_studys_trial(setup):
    """The report's pushed walk is trial 0 of the study at that push: same plant, same pushes, same
    outcome, and its record is consistent (drift per stride, stride ends, the replans it counts)."""
    from driftless.experiments.robustness import RobustnessTrial
    pipe, env, plan, sup = setup
    kw = dict(mass_error=0.05, length_error=0.02, push_ns=1.0, push_every=8)
    trial = _study(setup, policy="replan", **kw).trials[0]
    study = RobustnessConfig(trials=1, seed=0, policy="replan", **kw)
    walk = trial_walk(pipe.walker_spec(), pipe.library.gaits, plan, env, study, sup, 0)
    assert RobustnessTrial.of(walk) == trial
    assert len(walk.executed_xy) == len(walk.drift_m) + 1 and len(walk.replans) <= trial.replans
    assert len(walk.z) == len(walk.executed_xy) and len(walk.outcomes) == walk.strides
    assert all(abs(np.hypot(*p.impulse) - 1.0) < 1e-12 for p in walk.pushes.values())
    taken = [o.push for o in walk.outcomes if o.push is not None]
    assert taken and all(np.allclose(r.impulse[:2], r.push.impulse) for r in taken)


def test_replanning_respects_the_dwell_time(setup):
    """With N_d = 3, every primitive the supervised walk switches away from was walked for at least
    3 strides, across its replans (repairs and searches alike) and the recoveries on R1; each
    replan is timed."""
    from driftless.experiments.robustness import Supervision
    pipe, env, plan, sup = setup
    slow = Supervision(dataclasses.replace(sup.inputs, planner=dataclasses.replace(sup.inputs.planner, dwell=3)),
                       sup.config)
    study = RobustnessConfig(trials=2, seed=0, mass_error=0.05, length_error=0.02, push_ns=1.0, push_every=8,
                             policy="replan")
    walk = trial_walk(pipe.walker_spec(), pipe.library.gaits, plan, env, study, slow, 1)
    assert walk.replan_count >= 1 and len(walk.replan_s) == walk.replan_count
    assert 0 <= walk.repaired <= walk.replan_count and all(t > 0 for t in walk.replan_s)
    p = walk.primitives
    assert len(p) == len(walk.drift_m)
    cuts = np.flatnonzero(np.diff(p)) + 1
    runs = np.diff(np.concatenate([[0], cuts, [len(p)]]))
    assert len(runs) > 1 and runs[:-1].min() >= 3


def _trial_at_2_ns(setup, trial: int, **recovery):
    """Trial ``trial`` of the study at 2 N s (``--seed 0``, 5 % mass and 2 % length error,
    replanning), walked with the defaults' ``[recovery]`` settings changed by ``recovery``."""
    pipe, env, plan, sup = setup
    study = RobustnessConfig(trials=20, seed=0, mass_error=0.05, length_error=0.02, push_ns=2.0, push_every=8,
                             policy="replan")
    spec = pipe.walker_spec()
    spec = dataclasses.replace(spec, recovery=dataclasses.replace(spec.recovery, **recovery))
    return trial_walk(spec, pipe.library.gaits, plan, env, study, sup, trial)


def test_the_preferred_stall_margin_carries_a_perturbed_plant_over_a_backward_push(setup):
    """Trial 4 of the study at 2 N s (``--seed 0``, 5 % mass and 2 % length error, replanning):
    after a push backward and to the right at 0.87 of a step, the first path predicted to keep
    0.2 rad/s keeps 0.208 on the controller's model, and on the trial's plant the next step rolls
    back. Preferring a path that keeps 0.3 rad/s ([recovery] prefer_thetadot_rad_s, the margin the
    library's gaits are optimised with) the walk reaches the goal."""
    assert setup[0].walker_spec().recovery.prefer_thetadot_rad_s == 0.3
    walk = _trial_at_2_ns(setup, 4)
    assert walk.reached_goal and not walk.fell
    walk = _trial_at_2_ns(setup, 4, prefer_thetadot_rad_s=0.2)
    assert walk.fell and walk.failure.startswith("clearance")


def test_with_the_tracking_bound_the_perturbed_plant_reaches_the_goal_where_it_slipped(setup):
    """Trial 2 of the study at 2 N s (``--seed 0``, the seed of the issue's target). Without the
    tracking bound it slips at its last push, forward and to the side at the start of a step. The
    walks part at the push at 0.87 of a step 31 strides in: there the first path predicted to keep
    0.3 rad/s leaves its outputs 0.34 rad from the path on the controller's model, and the pick
    with [recovery] max_tracking_error_rad (0.12 rad) goes on to one that keeps them within 0.09.
    The tracked walk reaches the goal (the study's 20 of 20, docs/push_recovery.md)."""
    assert setup[0].walker_spec().recovery.max_tracking_error_rad == 0.12
    walk = _trial_at_2_ns(setup, 2)
    assert walk.reached_goal and not walk.fell
    walk = _trial_at_2_ns(setup, 2, max_tracking_error_rad=10.0)
    assert walk.fell and walk.failure.startswith("friction")
