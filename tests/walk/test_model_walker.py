"""The model walker: a plant that is not the model runs the compiled closed loop with its
parameters as an input, and equals the reference (SciPy's DOP853 on Pinocchio's dynamics under
the controller's compiled u*) to 1e-9."""

import numpy as np
import pytest

from driftless.control.symbolic import N_PARAMS, param_vector, rnea, symbolic_chain
from driftless.gaits import load_library
from driftless.model.params import perturbed
from driftless.walk import ExecConfig, WalkerSpec

LIB = load_library()
TIGHT = ExecConfig(rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("seed,p", [(1, 0), (2, 1), (3, 2)])
def test_a_perturbed_plant_runs_compiled_and_equals_the_reference(seed, p):
    plant = perturbed(LIB.robot, 0.10, 0.04, np.random.default_rng(seed))
    fast = WalkerSpec(LIB.robot, TIGHT, samples=0).with_plant(plant).build()
    ref = WalkerSpec(LIB.robot, TIGHT, samples=0, backend="pinocchio").with_plant(plant).build()
    g = LIB.gaits[p]
    st = fast.reset(g, LIB.fixed_points[p] + [0.01, -0.003])
    a, b = fast.stride_from(g, st), ref.stride_from(g, st)
    assert np.max(np.abs(a.z_next - b.z_next)) < 1e-9 and np.max(np.abs(a.com_end - b.com_end)) < 1e-9
    assert a.duration == pytest.approx(b.duration, abs=1e-9)
    nominal = WalkerSpec(LIB.robot, TIGHT, samples=0).build()
    assert np.max(np.abs(nominal.stride_from(g, st).z_next - a.z_next)) > 1e-4  # the plant is another robot


def test_the_symbolic_chain_is_the_numeric_one_at_the_robots_numbers():
    """RNEA with the parameters as symbols, evaluated at a robot's vector, equals the numeric
    chain's, torques and ground force, at random states."""
    import casadi as ca
    from driftless.model.robot import BipedModel
    plant = perturbed(LIB.robot, 0.2, 0.1, np.random.default_rng(7))
    q, qd, qdd, theta = ca.SX.sym("q", 9), ca.SX.sym("qd", 9), ca.SX.sym("qdd", 9), ca.SX.sym("t", N_PARAMS)
    sym = ca.Function("s", [q, qd, qdd, theta], list(rnea(symbolic_chain(theta), q, qd, qdd)))
    num = ca.Function("n", [q, qd, qdd], list(rnea(BipedModel(plant).chain, q, qd, qdd)))
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = [rng.uniform(-0.5, 0.5, 9), rng.normal(size=9), rng.normal(size=9)]
        for a, b in zip(sym(*x, param_vector(plant)), num(*x)):
            assert np.allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-12)
    assert len(param_vector(plant)) == N_PARAMS == 19  # every number of RobotParams
