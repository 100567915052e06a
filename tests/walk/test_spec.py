"""Walker specs: plain data that builds its walker once per process, anywhere."""

import pickle

import pytest

from driftless.errors import ConfigError
from driftless.gaits import load_library
from driftless.model.params import perturbed
from driftless.walk import ExecConfig, ModelWalker, WalkerSpec

LIB = load_library()


def test_equal_specs_share_one_walker_and_a_plant_gets_its_own():
    a = WalkerSpec(LIB.robot, ExecConfig(), samples=0)
    b = pickle.loads(pickle.dumps(a))  # what a Dask worker receives
    assert b == a and b.build() is a.build() and isinstance(a.build(), ModelWalker)
    assert WalkerSpec(LIB.robot, samples=3).build() is not a.build()
    import numpy as np
    plant = perturbed(LIB.robot, 0.05, 0.02, np.random.default_rng(0))
    p = a.with_plant(plant)
    w1, w2 = p.build(), p.build()
    assert w1 is not w2 and w1.plant.params == plant and w1.law.model.params == LIB.robot
    assert a.with_plant(LIB.robot) == a  # the controller's own robot is no other plant


def test_the_spec_carries_the_loop_settings():
    w = WalkerSpec(LIB.robot, ExecConfig(kp=50.0, kd=5.0, rtol=1e-8, friction=0.5), samples=4).build()
    assert (w.law.kp, w.law.kd, w.rtol, w.friction, w.n_samples) == (50.0, 5.0, 1e-8, 0.5, 4)
    assert WalkerSpec(LIB.robot).build().n_samples == ExecConfig().samples_per_phase


@pytest.mark.parametrize("kw", [dict(engine="bullet"), dict(backend="euler")])
def test_bad_specs_are_config_errors(kw):
    with pytest.raises(ConfigError):
        WalkerSpec(LIB.robot, **kw)
