"""A step back in MuJoCo (``walk.mujoco_step_back``): R1 of the shipped library pushed backward by
3 N s at its step's start, above its bound, slips without it; with it MuJoCo's robot puts the
swing plate down behind the stance plate, stands on both, re-steps, and walks on its orbit."""

import numpy as np
import pytest

from driftless.control.reaction import RecoveryConfig
from driftless.errors import GaitFailure
from driftless.gaits import load_library
from driftless.walk import ExecConfig, Push, WalkerSpec
from tests.step_backs import pushed_walk

pytest.importorskip("mujoco")

LIB = load_library()
PUSH = Push(0, 0.0, (-3.0, 0.0))  # 3 N s backward at the first step's start
ON = WalkerSpec(LIB.robot, ExecConfig(), engine="mujoco", samples=0, recovery=RecoveryConfig(step_back=True))
OFF = WalkerSpec(LIB.robot, ExecConfig(), engine="mujoco", samples=0)


def test_the_push_fells_mujocos_robot_without_the_step_back():
    with pytest.raises(GaitFailure) as fell:
        pushed_walk(OFF, PUSH)
    assert fell.value.kind == "slip"


def rested_behind(w, outs) -> bool:
    """Whether the swing plate's toe rested on the ground (within 2 mm) more than 0.1 m behind the
    stance toe in the pushed step, whose samples hold the catch and double support."""
    toe = np.array([w.law.model.swing_toe(q) for q in outs[0].records[0][1].q])
    return bool(np.any((toe[:, 2] < 2e-3) & (toe[:, 0] < -0.1)))


def settled(outs) -> bool:
    """Whether the walk is on MuJoCo's own orbit: the last two strides' z within 0.02 (rad/s)."""
    return bool(np.linalg.norm(outs[2].z_next - outs[1].z_next) < 0.02)


@pytest.fixture(scope="module")
def stepped_back():
    return pushed_walk(ON, PUSH)


def test_the_swing_plate_lands_behind_the_stance_plate_and_the_walk_goes_on(stepped_back):
    w, outs = stepped_back
    assert rested_behind(w, outs), "the swing toe never rested behind the stance toe"
    # the walk is back on MuJoCo's own orbit: the next strides repeat z to within MuJoCo's noise
    zs = np.array([o.z_next for o in outs])
    assert np.linalg.norm(zs[0] - LIB.fixed_points[0]) < 0.05, zs
    assert settled(outs), zs


def test_every_torque_is_within_the_motors_and_u3_within_the_plate(stepped_back):
    _, outs = stepped_back
    for _, r in outs[0].records:
        F = r.grf[:, 2]
        assert np.max(np.abs(r.u)) <= 150.0 + 1e-9
        # u3 is clipped to 0.054 F_z on the load measured a simulation step before the sample's:
        # within the whole plate's 0.06 F_z wherever the plate carries the robot
        loaded = F > 50.0
        assert np.all(np.abs(r.u[loaded, 0]) <= 0.06 * F[loaded])


@pytest.mark.slow
def test_a_near_stall_steps_back_and_stands():
    """R3 pushed back by 2 N s at its step's start: the model predicts the step to pass below 0.2
    rad/s (a near stall). Without the step back MuJoCo's robot slips; with it the swing plate rests
    behind the stance plate and the walk goes on. Its first plan, keeping 0.3 rad/s in the
    re-step, needs the longest double support and is refused (``walk.step_back.stretched``); the
    plan keeping 0.2 is taken. (Slow: two IPOPT plans, about 90 s; the planner's choices are
    tested in ``tests/walk/test_step_back.py``.)"""
    push = Push(0, 0.0, (-2.0, 0.0))
    with pytest.raises(GaitFailure):
        pushed_walk(OFF, push, primitive=2)
    w, outs = pushed_walk(ON, push, primitive=2)
    assert rested_behind(w, outs), "no step back"
    assert settled(outs), [o.z_next for o in outs]


@pytest.mark.slow
def test_a_plate_that_lands_early_and_bounces_off_is_caught_again(monkeypatch):
    """R2 pushed back by 2 N s at its step's start, its re-step planned to keep 0.25 rad/s: the
    swing plate touches the ground 37 ms before the planned catch's end and bounces off (the plan
    gives it no force before double support). It is held level and aimed down again, lands a
    second time and the walk goes on; before, it fell with "the rear foot lifted off before the
    release". (Slow: one IPOPT plan, about 60 s.)"""
    import dataclasses

    from driftless.walk import model_walker, mujoco_step_back
    monkeypatch.setattr(model_walker, "restep_floors",
                        lambda config, recovery, near_stall: (dataclasses.replace(config, min_thetadot=0.25),))
    landings = []
    free = mujoco_step_back._free_rear_foot
    monkeypatch.setattr(mujoco_step_back, "_free_rear_foot",
                        lambda plant, swing: (landings.append(float(plant.d.time)), free(plant, swing)))
    w, outs = pushed_walk(ON, Push(0, 0.0, (-2.0, 0.0)), primitive=1)
    assert len(landings) == 2, landings
    assert settled(outs), [o.z_next for o in outs]
