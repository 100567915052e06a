"""Walkers: plants that walk the library's primitives under the HZD law (``walk.Walker``): our
full-order model (``ModelWalker``) and MuJoCo's plant (``MujocoWalker``, built by a
``WalkerSpec`` with engine "mujoco"; not imported here, so that ``mujoco`` loads only when used)."""

from .model_walker import ModelWalker, initial_state
from .outcome import Frame, PushRecord, StrideOutcome, WalkState
from .push import Push
from .settings import ExecConfig, MujocoConfig
from .spec import ENGINES, WalkerSpec
from .sway import sway_margin
from .walker import Walker

__all__ = ["ModelWalker", "initial_state", "Frame", "PushRecord", "StrideOutcome", "WalkState", "Push",
           "ExecConfig", "MujocoConfig", "ENGINES", "WalkerSpec", "sway_margin", "Walker"]
