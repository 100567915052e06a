"""The controller on MuJoCo's plant (walk.mujoco_walker, walk.mujoco_plant): the coordinate map,
the torque map, and a walk."""

import numpy as np
import pytest

from driftless.model.mirror import zyx_euler
from driftless.walk import Frame, MujocoConfig, WalkerSpec
from driftless.walk.mujoco_plant import _rmy, _rx, _rz, xyz_angles

pytest.importorskip("mujoco")
CFG = MujocoConfig()


def test_euler_angle_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b, c = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        assert np.allclose(zyx_euler(_rz(a) @ _rmy(b) @ _rx(c)), (a, b, c))
        assert np.allclose(xyz_angles(_rx(a) @ _rmy(b) @ _rz(c)), (a, b, c))


@pytest.fixture(scope="module")
def walker():
    from driftless.gaits import load_library
    lib = load_library()
    return WalkerSpec(lib.robot, engine="mujoco").build(), lib


def _random_state(walker, rng, mirrored):
    w, lib = walker
    surf = w.law.surface(lib.gaits[0])
    q = surf.q_plus + rng.uniform(-0.1, 0.1, 9)
    qd = rng.uniform(-1, 1, 9)
    return q, qd, Frame(np.array([0.3, -0.2, 0.0]), mirrored)


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_state_map_round_trip_and_plates(walker, mirrored):
    """model -> MuJoCo -> model gives the state back; the stance plate rests level on the ground
    under the model's toe."""
    w, _ = walker
    rng = np.random.default_rng(1 + mirrored)
    stance = "right" if mirrored else "left"
    for _ in range(5):
        q, qd, frame = _random_state(walker, rng, mirrored)
        w.plant.set_state(q, qd, frame, w.kin, 0.4, CFG.fd_step)
        q2, qd2 = w.plant.model_state(stance, CFG.fd_step)
        assert np.allclose(q2, q, atol=1e-10) and np.allclose(qd2, qd, atol=1e-6)
        d, b = w.plant.d, w.plant.body
        foot = b[f"{stance}_foot"]
        assert np.allclose(d.xpos[foot], frame.p, atol=1e-10)
        assert np.allclose(d.xmat[foot].reshape(3, 3), _rz(0.4), atol=1e-10)  # level, yawed 0.4 rad
        assert np.allclose(d.cvel[foot], 0, atol=1e-6)  # the stance plate keeps still


def _steps(w, lib, mirrored, n, cop_margin=None, max_torque=None, load_gate=None):
    """The C loop set up on R1's first step from z*_1 (in right stance, mirrored, when asked), then
    ``n`` simulation steps; returns (the normal force on the stance plate before the last step,
    the loop)."""
    import ctypes

    from driftless.walk import Frame
    from driftless.walk.mujoco_loop import Event
    g = lib.gaits[0]
    w.reset(g, np.array(lib.reports[0].z_star), (0.0, 0.0, 0.0))
    if mirrored:
        w.frame = Frame(w.frame.p, True)
        w.plant.set_state(w.q, w.qd, w.frame, w.kin, 0.3, CFG.fd_step)
    step = w.law.begin_step(g, g, w.q, w.qd, -1.0 if mirrored else 1.0)
    walk = w._begin(step, None)
    L = w._loop
    if cop_margin is not None:
        L.cop_margin = cop_margin
    if max_torque is not None:
        L.max_torque = max_torque
    if load_gate is not None:  # as after a push's reaction
        L.load_gate, L.gate_on = load_gate, 1
    for _ in range(n):
        before = w.plant.plate_force(w.stance)
        w.measured = w.plant.d.qpos.copy(), w.plant.d.qvel.copy()  # the state the loop measures (its mj_step1)
        assert walk(w.plant.m._address, w.plant.d._address, ctypes.byref(L), 1) == Event.BUDGET
    return before, L


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_the_loop_writes_a_sample_every_sample_every_steps(walker, mirrored):
    """The C loop's samples: one every ``[mujoco] sample_every`` steps, the loop's own q, qd, u and
    y of that step, and the ground's force on the stance plate equal to the plant's Python sum
    over its contacts (world axes)."""
    w, lib = walker
    every = w._loop.sample_every
    _, L = _steps(w, lib, mirrored, 2 * every + 3)
    got = w._samples.taken()
    assert L.n_samples == 2 and all(len(a) == 2 for a in got.values())
    from driftless.walk.mujoco_loop import as_array
    _, L = _steps(w, lib, mirrored, 2 * every)  # the last step is a sample's: compare with that state
    got = w._samples.taken()
    for name in ("q", "qd", "u", "y"):
        assert np.array_equal(got[name][-1], as_array(getattr(L, name))), name
    assert np.allclose(got["grf"][-1], w.plant.ground_force(w.stance), rtol=1e-12, atol=1e-12)
    assert got["grf"][-1][2] > 100.0  # the stance plate carries the robot
    assert got["t"][-1, 0] == pytest.approx(L.t_before)


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_torque_map_does_the_models_work(walker, mirrored):
    """At a state where the plates keep still (just placed), the motor commands the C loop writes do
    the same power on MuJoCo's joints as the u it applied does on the model's q3..q9; the stance
    foot's yaw and pitch get no torque."""
    from driftless.walk.mujoco_loop import as_array
    w, lib = walker
    _, L = _steps(w, lib, mirrored, 1, cop_margin=1.0)
    pl, stance = w.plant, w.stance
    swing = "left" if stance == "right" else "right"
    model_joints = [f"{stance}_ankle_roll", f"{stance}_knee", f"{stance}_hip_pitch", f"{stance}_hip_roll",
                    f"{swing}_hip_roll", f"{swing}_hip_pitch", f"{swing}_knee"]
    qvel = w.measured[1]  # the velocities the loop measured the state at
    power = sum(pl.d.ctrl[pl.act[j]] * qvel[pl.vadr[j]] for j in model_joints)
    u, qd = as_array(L.u), as_array(L.qd)
    assert np.isclose(power, u @ qd[2:], rtol=1e-7, atol=1e-7) and np.max(np.abs(u)) > 1.0
    assert pl.d.ctrl[pl.act[f"{stance}_ankle_pitch"]] == 0 and pl.d.ctrl[pl.act[f"{stance}_ankle_yaw"]] == 0


@pytest.mark.parametrize("mirrored", [False, True], ids=["left_stance", "right_stance"])
def test_the_loop_measures_the_state_as_the_coordinate_map_does(walker, mirrored):
    """The C loop's exact qd (the tibia's angular velocity, the joint rates) is the central
    difference of the coordinate map along MuJoCo's velocity, to the differences' accuracy, and
    its q is the map's."""
    from driftless.walk.mujoco_loop import as_array
    w, lib = walker
    _, L = _steps(w, lib, mirrored, 5)
    pl = w.plant
    saved = pl.d.qpos.copy(), pl.d.qvel.copy()
    pl.d.qpos[:], pl.d.qvel[:] = w.measured  # the state the loop measured last
    q, qd = pl.model_state(w.stance, CFG.fd_step)
    pl.d.qpos[:], pl.d.qvel[:] = saved
    assert np.allclose(as_array(L.q), q, atol=1e-12) and np.allclose(as_array(L.qd), qd, atol=1e-7)
    assert np.max(np.abs(qd)) > 0.1


def test_stance_roll_torque_keeps_the_centre_of_pressure_on_the_plate(walker):
    """With the CoP margin cut to 0.01 % of the plate, the loop saturates the ankle roll at 0.01 % of
    half-width times the plate's load; with the default margin it applies the law's u3 as it is."""
    from driftless.model.mjcf import PLATE_HALF_M
    from driftless.walk.mujoco_loop import as_array
    w, lib = walker
    bit = False
    for margin in (1e-4, CFG.cop_margin):
        force, L = _steps(w, lib, False, 10, cop_margin=margin)
        limit = margin * PLATE_HALF_M * force
        law, applied = as_array(L.u_law)[0], as_array(L.u)[0]
        tau = abs(w.plant.d.ctrl[w.plant.act[f"{w.stance}_ankle_roll"]])
        assert force > 100 and tau == pytest.approx(abs(applied), abs=1e-12)
        assert applied == pytest.approx(np.clip(law, -limit, limit), abs=1e-12)
        bit = bit or abs(law) > limit
    assert bit, "the saturation never acted: the case tests nothing"


def test_the_loop_holds_every_torque_within_the_motors_limit(walker):
    """The loop applies each of the law's torques within ``[execute] max_torque_nm`` (150 N m, the
    MJCF motors'), u3 within the smaller of it and the plate's limit; with the limit cut to 3 N m
    it clips where the law asks for more, and with the default it applies the law as it is. The
    predictions on the controller's model run the same motors."""
    from driftless.model.mjcf import PLATE_HALF_M, TORQUE_LIMIT_NM
    from driftless.walk import ExecConfig
    from driftless.walk.mujoco_loop import as_array
    w, lib = walker
    assert w._loop.max_torque == TORQUE_LIMIT_NM and w._predictor.max_torque == TORQUE_LIMIT_NM
    clipped = 0
    for limit in (3.0, TORQUE_LIMIT_NM):
        force, L = _steps(w, lib, False, 10, max_torque=limit)
        law, applied = as_array(L.u_law), as_array(L.u)
        plate = min(CFG.cop_margin * PLATE_HALF_M * force, limit)
        assert applied[0] == pytest.approx(np.clip(law[0], -plate, plate), abs=1e-12)
        assert np.allclose(applied[1:], np.clip(law[1:], -limit, limit), atol=1e-12, rtol=0)
        clipped += int(np.sum(np.abs(law[1:]) > limit))
    assert clipped > 0, "the limit never acted: the case tests nothing"
    w._loop.max_torque = TORQUE_LIMIT_NM
    low = WalkerSpec(lib.robot, ExecConfig(max_torque_nm=40.0), engine="mujoco").build()
    assert low._loop.max_torque == 40.0 and low._predictor.max_torque == 40.0


def test_after_a_reaction_the_loop_scales_the_torques_by_the_plate_load(walker):
    """``[mujoco] push_load_gate_n``: once the walker has reacted to a push (``gate_on``), each
    torque but u3 is the law's (within the motors) times F / gate where the stance plate carries F
    less than the gate, and the law's as it is where it carries more; a new step turns it off."""
    from driftless.model.mjcf import TORQUE_LIMIT_NM
    from driftless.walk.mujoco_loop import as_array
    w, lib = walker
    assert w._loop.load_gate == CFG.push_load_gate_n == 100.0
    for factor, scaled in ((4.0, True), (0.5, False)):
        force = _steps(w, lib, False, 10)[0]
        force, L = _steps(w, lib, False, 10, load_gate=factor * force)
        law, applied = as_array(L.u_law), as_array(L.u)
        gate = min(force / L.load_gate, 1.0)
        assert force > 100 and (gate < 1.0) == scaled
        assert np.allclose(applied[1:], gate * np.clip(law[1:], -TORQUE_LIMIT_NM, TORQUE_LIMIT_NM),
                           atol=1e-12, rtol=0)
        assert np.max(np.abs(law[1:])) > 1.0  # the torques are not all zero: the case tests something
    w._begin(w.law.begin_step(lib.gaits[0], lib.gaits[0], w.q, w.qd, 1.0), None)
    assert w._loop.gate_on == 0
    w._loop.load_gate = CFG.push_load_gate_n


@pytest.mark.parametrize("cop_margin", [0.5, CFG.cop_margin])
def test_the_prediction_clips_the_ankle_roll_where_this_loop_does(walker, cop_margin):
    """The reaction's prediction on the controller's model runs the foot the MuJoCo loop enforces:
    u3 within ``cop_margin`` of the plate's half-width times the load, not the model's whole plate."""
    import dataclasses
    from driftless.model.mjcf import PLATE_HALF_M
    w, lib = walker
    spec = WalkerSpec(lib.robot, engine="mujoco", mujoco=dataclasses.replace(CFG, cop_margin=cop_margin))
    assert spec.build()._predictor.max_cop == pytest.approx(cop_margin * PLATE_HALF_M, abs=1e-15)


def test_r1_walks_five_strides_in_mujoco(walker):
    """R1 from its fixed point: five strides on MuJoCo's plant without a fall, z near z*_1, the
    heading kept, about five strides' length covered."""
    w, lib = walker
    g, rep = lib.gaits[0], lib.reports[0]
    w.reset(g, np.array(rep.z_star), (0.0, 0.0, 0.0))
    out = [w.stride(g) for _ in range(5)]
    z = np.array([o.z_next for o in out])
    assert np.max(np.abs(z - rep.z_star)) < 0.06
    dq1 = [o.dq1 for o in out]
    assert abs(sum(dq1)) < 0.15 and all(abs(x) < 0.05 for x in dq1[1:]), dq1  # the start settles in stride 1
    dist = np.linalg.norm(out[-1].com_end[:2] - out[0].com_start[:2])
    assert abs(dist - 5 * 2 * rep.step_length_m) < 0.15 * dist
    # soft contact: 5 ms after a touchdown the measured velocities differ from the rigid map's by
    # about 0.6 rad/s (measured 0.54 to 0.68 on the orbit), not by nothing and not by a fall's
    assert all(0.01 < o.impact_error < 1.5 and np.isfinite(o.max_abs_y) for o in out[1:])


def test_the_c_loop_walks_the_python_loops_strides():
    """The loop in C measures qd exactly where the Python loop before it took central differences
    (error ~1e-9), and it measures on MuJoCo's own mj_step1 kinematics instead of a copy of the
    state: from the fig5 plan's root, its first stride lands where the Python loop's did to 1e-7;
    the next ones within what a touchdown found one 0.5 ms step earlier or later moves (a 1e-8
    difference can move a touchdown across the step grid: z then differs by about |z'| dt, and
    |z'| stays below 10 rad/s^2)."""
    import json
    from pathlib import Path

    from driftless.model.mjcf import TIMESTEP_S
    from driftless.pipeline import Pipeline, RunConfig
    from driftless.planning import load_environment
    root = Path(__file__).resolve().parents[2]
    ref = json.loads((root / "tests" / "data" / "golden" / "mujoco_python_loop_strides.json").read_text())
    pipe = Pipeline(RunConfig(), progress=False)
    plan = pipe.plan(load_environment(root / "environments" / "fig5.toml"), "awaf")
    w = pipe.walker_spec("mujoco").build()
    w.reset(pipe.library.gaits[int(plan.primitives[0])], plan.z[0], tuple(plan.poses[0]))
    step = 10.0 * TIMESTEP_S  # one step of the grid
    for k, tol in ((1, 1e-7), (2, step), (3, 2 * step)):
        o = w.stride(pipe.library.gaits[int(plan.primitives[k - 1])])
        assert np.max(np.abs(o.z_next - ref["z"][k])) < tol, (k, o.z_next, ref["z"][k])
        assert np.max(np.abs(o.com_end[:2] - ref["executed_xy"][k])) < tol


def test_the_stance_plate_bounces_after_a_touchdown():
    """The premise of ``[mujoco] react_after_s``: after a touchdown on R1's orbit the new stance
    plate's load falls below a tenth of the weight within some 25 ms, and carries the weight again
    by 40-80 ms."""
    import dataclasses
    from driftless.gaits import load_library
    lib = load_library()
    spec = WalkerSpec(lib.robot, engine="mujoco", samples=1, mujoco=dataclasses.replace(CFG, sample_every=1))
    w = spec.build()
    g = lib.gaits[0]
    w.reset(g, np.array(lib.reports[0].z_star), (0.0, 0.0, 0.0))
    w.stride(g)
    out = w.stride(g)
    r = out.records[-1][1]  # the stride's last step, from its touchdown on
    t, fz = r.t - r.t[0], r.grf[:, 2]
    weight = w.plant.m.body_subtreemass[0] * 9.81
    assert np.min(fz[(t > 0.005) & (t < 0.025)]) < 0.1 * weight
    assert np.all(np.abs(fz[(t > 0.04) & (t < 0.08)] - weight) < 0.2 * weight)
