"""Walkers for the tests: our full-order model under the HZD law, with explicit settings."""

from driftless.control.law import HZDLaw
from driftless.walk import ModelWalker


def model_walker(model, kp=100.0, kd=20.0, feedback=None, controller=None, **kw) -> ModelWalker:
    """A ModelWalker of ``model`` (the plant) under the law of ``controller`` (default: the plant)."""
    return ModelWalker(model, HZDLaw(controller or model, kp, kd, feedback), **kw)
