"""The same checks on every walker (issue 26): our model (nominal), our model on a plant that is
not the controller's (5 % mass, 2 % length), and MuJoCo's plant. R1 from z*_1 stays near its fixed
point for ten strides; a push changes the CoM's momentum by the impulse plus the ground's (and
horizontally by about P, which a near-vertical stance leg barely resists); every outcome field is
finite and shaped; the right step of the symmetric gait is the mirror image of the left step."""

import numpy as np
import pytest

from driftless.gaits import load_library
from driftless.model.params import perturbed
from driftless.walk import Push, StrideOutcome, Walker, WalkerSpec

pytest.importorskip("mujoco")

LIB = load_library()
PLANT = perturbed(LIB.robot, 0.05, 0.02, np.random.default_rng(3))
# walker -> (how near R1's z stays to z*_1 over ten strides, rad/s; the momentum balance's tolerance, N s;
# how near the right step's end state is to the left step's, rad/s)
WALKERS = {"model": (1e-5, 1e-9, 1e-7), "perturbed": (0.05, 1e-9, 2e-3), "mujoco": (0.06, 3e-3, 0.05)}


def _spec(name) -> WalkerSpec:
    spec = WalkerSpec(LIB.robot, engine="mujoco" if name == "mujoco" else "model")
    return spec.with_plant(PLANT) if name == "perturbed" else spec


@pytest.fixture(scope="module", params=list(WALKERS))
def walked(request):
    """Ten strides of R1 from z*_1 on each walker: (name, walker, outcomes)."""
    w = _spec(request.param).build()
    w.reset(LIB.gaits[0], np.array(LIB.reports[0].z_star), (0.5, -0.3, 0.2))
    assert isinstance(w, Walker)
    return request.param, w, [w.stride(LIB.gaits[0]) for _ in range(10)]


def test_r1_stays_near_its_fixed_point(walked):
    name, w, out = walked
    z = np.array([o.z_next for o in out])
    assert np.max(np.abs(z - LIB.reports[0].z_star)) < WALKERS[name][0]  # (z*_1 of the optimiser's RK4 grid)
    if name == "model":
        assert np.max(np.abs(z[-1] - z[-2])) < 1e-9  # converged onto its own orbit (eigenvalues 0.1)
    assert np.array_equal(w.state.z, out[-1].z_next)  # the walker owns its state: the last stride's end
    assert all(abs(o.dq1) < 0.05 for o in out[1:])
    steps = [np.linalg.norm(o.com_end[:2] - o.com_start[:2]) for o in out]
    assert np.allclose(steps, 2 * LIB.reports[0].step_length_m, rtol=0.1)


def test_every_outcome_field_is_real(walked):
    """No zero-filled records: times increase, samples are finite, the ground pushes up, the
    outputs stay small, and the outcome's numbers are finite."""
    _, _, out = walked
    for o in out:
        assert isinstance(o, StrideOutcome) and o.duration > 0.5 and np.isfinite(o.max_abs_y)
        assert 0 <= o.max_abs_y < 0.05 and np.isfinite(o.impact_error) and o.push is None
        for v in (o.z_next, o.com_start, o.com_end, o.state.q, o.state.qd):
            assert np.all(np.isfinite(v))
        assert len(o.records) >= 2 and sum(r.touchdown for _, r in o.records) == 2
        for _, r in o.records:
            n = len(r.t)
            assert n >= 1 and r.q.shape == (n, 9) and r.qd.shape == (n, 9) and r.u.shape == (n, 7)
            assert r.grf.shape == (n, 3) and r.y.shape == (n, 7) and np.all(np.diff(r.t) > 0)
            for v in (r.q, r.qd, r.u, r.grf, r.y):
                assert np.all(np.isfinite(v))
            assert np.all(r.grf[:, 2] > 0) and np.max(np.abs(r.u)) > 1.0
        touchdowns = [r for _, r in o.records if r.touchdown]
        assert all(r.impact is not None for r in touchdowns)
        assert len(o.com_path) == sum(len(r.t) for _, r in o.records) and np.all(np.isfinite(o.com_path))


def test_the_right_step_mirrors_the_left_step(walked):
    """R1 is symmetric: on its orbit the mirrored right step ends where the left step ends (model
    coordinates), and its CoM displacement is the left step's mirrored about the heading."""
    name, w, out = walked
    o = out[-1]
    ends = [(f, r) for f, r in o.records if r.touchdown]
    (f1, r1), (f2, r2) = ends
    z1 = np.array([r1.qd_end[0], -r1.qd_end[1] - r1.qd_end[3] / 2])
    assert np.allclose(z1, o.z_next, atol=WALKERS[name][2])
    assert not f1.mirrored and f2.mirrored
    mid = f1.point(o.plant.com(r1.q_end))
    d1, d2, u = (mid - o.com_start)[:2], (o.com_end - mid)[:2], (o.com_end - o.com_start)[:2]
    u /= np.linalg.norm(u)
    tol = 1e-7 if name == "model" else 0.02
    assert abs(d1 @ u - d2 @ u) < tol  # the two steps advance alike along the walking line
    assert abs(r1.t_end - (o.duration - r1.t_end)) < tol  # and take as long
    walking = np.arctan2(u[1], u[0])
    yaw_start, yaw_mid = o.heading_start - walking, f1.yaw(o.plant.heading(r1.q_end)) - walking
    assert abs(yaw_mid + yaw_start) < tol and abs(yaw_start) > 1e-3  # the pelvis yaws to either side in turn


@pytest.mark.parametrize("name", list(WALKERS))
def test_a_push_changes_the_momentum_by_the_impulse_and_the_grounds(name):
    """m (v+ - v-) = P + J_ground - m g T e_z, with J_ground what the plant's stance took (the
    model's pin, MuJoCo's contact forces). The stance leg is near vertical at mid-stance, so it
    barely resists a horizontal push: the horizontal CoM velocity changes by about P / m."""
    w = _spec(name).build()
    g = LIB.gaits[0]
    w.reset(g, np.array(LIB.reports[0].z_star))
    w.stride(g)
    P = np.array([2.0, -1.0])
    o = w.stride(g, Push(0, 0.5, tuple(P)))
    r = o.push
    assert r is not None and np.allclose(r.impulse[:2], P) and r.duration_s >= 0
    m = (w.plant.total_mass if name != "mujoco" else w.plant.mass)
    dp = m * (r.com_velocity_after - r.com_velocity_before)
    assert np.allclose(dp, r.impulse + r.ground_impulse - [0.0, 0.0, m * 9.81 * r.duration_s], atol=WALKERS[name][1])
    assert np.allclose(dp[:2], P, rtol=0, atol=0.1 * np.linalg.norm(P))
    assert np.linalg.norm(r.ground_impulse[:2]) < 0.1 * np.linalg.norm(P) < r.ground_impulse[2] * 10


def test_the_engines_take_a_push_alike():
    """The ground's impulse under the same push, on our pinned model and on MuJoCo's plate, agrees
    to a tenth of a newton second."""
    took = {}
    for name in ("model", "mujoco"):
        w = _spec(name).build()
        w.reset(LIB.gaits[0], np.array(LIB.reports[0].z_star))
        took[name] = w.stride(LIB.gaits[0], Push(0, 0.3, (2.0, -1.0))).push.ground_impulse
    assert np.allclose(took["model"], took["mujoco"], atol=0.1), took
