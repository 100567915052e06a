"""The one walk loop (policy.run) and the open-loop policy: what is walked, what is recorded, and
the walks that end early (a fall, a plan already at its goal)."""

from types import SimpleNamespace

import numpy as np
import pytest

from driftless.errors import GaitFailure
from driftless.planning.rrt import PlannerConfig
from driftless.policy import Execution, OpenLoop, ReplanningSupervisor, SupervisorConfig, SupervisorInputs, run
from driftless.walk import Push

GAITS = [SimpleNamespace(name=n) for n in ("R1", "R2", "R3")]


class Stand:
    """A stand-in walker: 0.4 m east a stride, z = (0, 1); falls at stride ``fall_at``."""

    supports = frozenset({"push"})

    def __init__(self, fall_at=None):
        self.fall_at, self.walked, self.pushes = fall_at, [], []

    def reset(self, gait, z, pose):
        self.x, self.state = float(pose[0]), SimpleNamespace(z=np.array([0.0, 1.0]))

    def stride(self, gait, push=None):
        if len(self.walked) == self.fall_at:
            raise GaitFailure("normal_force", "stance normal force reached 0")
        self.walked.append(gait.name)
        self.pushes.append(push)
        x0, self.x = self.x, self.x + 0.4
        return SimpleNamespace(z_next=np.array([0.0, 1.0]), com_end=np.array([self.x, 0.0, 0.8]),
                               com_path=np.array([[x0 + 0.2, 0.01, 0.8], [self.x, 0.0, 0.8]]), heading_end=0.0,
                               duration=1.0, records=())


def _plan(prims, x0=0.0):
    m = len(prims)
    poses = np.column_stack([x0 + 0.4 * np.arange(m + 1), np.zeros(m + 1), np.zeros(m + 1)])
    return SimpleNamespace(primitives=np.asarray(prims, dtype=np.int64), poses=poses, z=np.tile([0.0, 1.0], (m + 1, 1)))


ENV = SimpleNamespace(goal=(2.0, 0.0), tolerance=0.25, segments_free=lambda a, b: np.ones(len(a), bool), movers=(),
                      clearance_at=lambda xy, t: np.full(len(xy), 1.0))


def test_open_loop_walks_the_plan_and_records_it():
    w, plan = Stand(), _plan([0, 1, 2, 1, 0])
    push = Push(1, 0.5, (1.0, 0.0))
    ex = run(plan, ENV, w, OpenLoop(GAITS), {3: push})
    assert isinstance(ex, Execution) and w.walked == ["R1", "R2", "R3", "R2", "R1"]
    assert w.pushes == [None, None, None, push, None] and ex.pushes == {3: push}
    assert ex.strides == 5 and ex.reached_goal and not ex.fell and not ex.collision
    assert np.allclose(ex.drift_m, 0.0) and ex.primitives.tolist() == [0, 1, 2, 1, 0]
    assert ex.executed_xy.shape == (6, 2) and ex.z.shape == (6, 2) and len(ex.path_xy) == 1 + 2 * 5
    assert ex.final_error_m == 0.0 and ex.replan_count == 0


def test_a_fall_ends_the_walk_as_a_fall():
    ex = run(_plan([0] * 5), ENV, Stand(fall_at=2), OpenLoop(GAITS))
    assert ex.fell and ex.strides == 2 and "normal force" in ex.failure and not ex.reached_goal
    assert np.isnan(ex.final_error_m)


@pytest.mark.parametrize("policy", ["open-loop", "replan"])
def test_a_plan_that_starts_at_its_goal_is_a_walk_that_has_arrived(policy):
    """A 0-stride plan (the start lies in the goal region): nothing is walked, the goal is reached."""
    w, plan = Stand(), _plan([], x0=2.1)
    awaf = SimpleNamespace(box=SimpleNamespace(contains=lambda z: np.ones(len(z), bool), center=(0.0, 1.0),
                                               radius=0.05))
    pol = OpenLoop(GAITS) if policy == "open-loop" else ReplanningSupervisor(
        GAITS, SupervisorInputs(awaf, (), PlannerConfig()), SupervisorConfig())
    ex = run(plan, ENV, w, pol)
    assert w.walked == [] and ex.strides == 0 and ex.reached_goal and not ex.fell and ex.failure == ""
    assert ex.final_drift_m == 0.0 and ex.max_drift_m == 0.0 and ex.summary()["strides"] == 0
