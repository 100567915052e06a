"""The bound of a backward push (issue 28): the analytic pendulum, and on the robot a push below
the bound survives where one above it falls, from the same state."""

import dataclasses
import math

import numpy as np
import pytest

from driftless.config import RunConfig
from driftless.errors import ConfigError
from driftless.experiments.push import PushConfig, gait_bound, push_study, pushed_trial
from driftless.gaits.optimize import GaitOptConfig
from driftless.model.mjcf import PLATE_HALF_M
from driftless.pipeline import Pipeline
from scipy.integrate import solve_ivp

from driftless.walk.bound import StepBound

M, L, S, OMEGA_MID, G = 32.0, 0.8, 0.37, 0.38, 9.81  # the numbers


@pytest.fixture(scope="module")
def pipe():
    return Pipeline(RunConfig(), progress=False)


def point_mass_step(mass: float, length: float, phi0: float, omega0: float, gravity: float,
                    n: int = 2001) -> StepBound:
    """The StepBound of a point mass on a rigid massless leg from ``phi0`` (rad from the vertical,
    < 0: behind the toe) at ``omega0`` (rad/s) up to the vertical, pushed at the mass
    perpendicular to the leg (the analytic case; ``push_height`` holds the leg length, the arm of
    such a push)."""
    phi = np.linspace(phi0, 0.0, n)
    omega = np.sqrt(np.maximum(omega0 ** 2 - 2.0 * gravity / length * (np.cos(phi) - np.cos(phi0)), 0.0))
    return StepBound((phi - phi0) / -phi0, mass * length ** 2 * omega, omega, np.full(n, length), np.zeros(n))


def pendulum_passes(length: float, phi0: float, omega0: float, gravity: float, t_max: float = 10.0) -> bool:
    """Whether a point mass on a rigid massless leg of ``length`` (m), from ``phi0`` (rad from the
    vertical, negative behind the pivot) at ``omega0`` (rad/s forward), reaches the vertical
    (simulated, not from energy: the check of the bound's energy argument).

    Returns:
        True when phi reaches 0 moving forward within ``t_max`` s.
    """
    def f(t, s):
        return [s[1], gravity / length * math.sin(s[0])]

    def top(t, s):
        return s[0]
    top.terminal, top.direction = True, 1

    def back(t, s):  # falls back: phi passes -pi/2
        return s[0] + math.pi / 2
    back.terminal = True
    r = solve_ivp(f, (0.0, t_max), [phi0, omega0], events=[top, back], rtol=1e-10, atol=1e-12)
    return bool(len(r.t_events[0]))


def test_the_point_mass_pendulum_gives_the_formula_and_its_simulation_agrees():
    """J_max = m L (sqrt(omega_mid^2 + omega_c^2) - omega_c) at the step's start, about 2.2 N s for
    the issue's numbers; the pendulum simulated from the pushed state passes at 0.99 J_max and
    falls back at 1.01 J_max; asking for theta' >= 0.1 rad/s at mid-stance lowers the bound."""
    phi0 = -math.asin(S / (2 * L))
    omega_c = math.sqrt(2 * 9.81 * (1 - math.cos(phi0)) / L)
    omega0 = math.sqrt(OMEGA_MID ** 2 + omega_c ** 2)
    step = point_mass_step(M, L, phi0, omega0, G)
    J = step.backward(0.0)
    assert J == pytest.approx(M * L * (omega0 - omega_c), rel=1e-9) and 2.0 < J < 2.3
    assert pendulum_passes(L, phi0, omega0 - 0.99 * J / (M * L), G)
    assert not pendulum_passes(L, phi0, omega0 - 1.01 * J / (M * L), G)
    assert 0.9 * J < step.backward(0.0, stall=0.1) < J
    mid = step.backward(0.5)  # half way up the barrier is lower: a larger push passes
    assert mid > J


def test_the_bound_has_no_value_for_pushes_without_a_backward_component():
    phi0 = -math.asin(S / (2 * L))
    step = point_mass_step(M, L, phi0, 1.0, G)
    assert math.isinf(step.at(0.0, 0.0)) and math.isinf(step.at(0.0, 90.0)) and math.isinf(step.at(0.3, -60.0))
    assert step.at(0.0, 135.0) == pytest.approx(step.backward(0.0) / math.cos(math.radians(45)))
    assert step.at(0.0, 225.0) == pytest.approx(step.at(0.0, 135.0))


@pytest.mark.parametrize("primitive", [0, 2])
def test_below_the_bound_the_robot_walks_on_above_it_it_falls(pipe, primitive):
    """From the same state (z*, the step's start), without the reaction (the library's own
    constraints, which the bound is of), a backward push at 0.75 of the bound is walked off and one
    at 1.3 of it falls: the bound is not vacuous. The reaction re-targets the constraints
    themselves (a longer h_c where the model predicts the default falls), and walks off the push
    at 1.3 of the library's bound (docs/push_recovery.md)."""
    spec = pipe.walker_spec(samples=0)
    off = dataclasses.replace(spec, recovery=dataclasses.replace(spec.recovery, enabled=False))
    g, z = pipe.library.gaits[primitive], pipe.fixed_points[primitive]
    J = gait_bound(off, g, z).at(0.0, 180.0)
    assert 0.8 < J < 3.0
    assert not pushed_trial(off, g, z, 180.0, 0.0, 0.75 * J, 3, 1e-3).fell
    assert pushed_trial(off, g, z, 180.0, 0.0, 1.3 * J, 3, 1e-3).fell
    assert not pushed_trial(spec, g, z, 180.0, 0.0, 1.3 * J, 3, 1e-3).fell


def test_push_json_carries_the_bound_per_direction_and_phase(pipe):
    c = PushConfig("R1", 1.0, phases=2, directions=4, strides=2)
    res = push_study(pipe.walker_spec(samples=0), pipe.library.gaits[0], pipe.fixed_points[0], c, progress=False)
    b = res.summary()["bound_ns"]
    assert len(b) == 4 and all(len(row) == 2 for row in b)
    assert b[0] == [None, None]  # forward
    assert all(x is not None and x > 1.0 for x in b[2])  # backward
    assert res.summary()["above_bound"] == 0 and res.summary()["falls_below_bound"] == 0


def test_a_gait_that_needs_a_foot_the_robot_lacks_is_refused():
    GaitOptConfig(max_cop_m=PLATE_HALF_M).validate()
    with pytest.raises(ConfigError, match="max_cop_m.*foot cannot give"):
        GaitOptConfig(max_cop_m=0.17).validate()
    from driftless.model.params import RobotParams
    r = RobotParams()
    big = dataclasses.replace(r, femur_length=1.2 * r.femur_length, tibia_length=1.2 * r.tibia_length)
    assert GaitOptConfig().for_robot(big).max_cop_m == PLATE_HALF_M  # a larger robot keeps the same foot
