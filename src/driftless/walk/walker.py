"""The walker interface: what every plant that walks the library's primitives provides
(docs/architecture.md §9).

A walker owns its state (the pre-impact state that ends its last stride). ``reset`` places it on
S cap Z of a gait at a reduced state z and a pose, as a plan's root node; ``stride`` walks one
stride of a gait from there, optionally pushed, and returns what it measured. ``supports`` names
what it can do beyond that: "push" (it takes pushes), "set_state" (it can continue from any
pre-impact state, ``set_state(state)``). Implemented by ``ModelWalker`` (our full-order model:
nominal, or a plant that is not the model under the model's controller) and ``MujocoWalker``
(MuJoCo's plant). Every walker runs the one control law, ``control.law.HZDLaw``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..control.gait import GaitParams
from ..control.law import HZDLaw
from .outcome import StrideOutcome, WalkState
from .push import Push


class OwnState:
    """The state a walker owns: set by its ``reset`` and strides, read as ``state``."""

    _state: WalkState | None = None

    @property
    def state(self) -> WalkState:
        """The pre-impact state that ends the last stride (or ``reset``'s)."""
        if self._state is None:
            raise ValueError("the walker has no state yet: call reset(gait, z, pose) first")
        return self._state


@runtime_checkable
class Walker(Protocol):
    """A plant walking the library's primitives under the HZD law."""

    supports: frozenset[str]
    law: HZDLaw

    @property
    def state(self) -> WalkState:
        """The pre-impact state that ends the last stride."""

    def reset(self, gait: GaitParams, z, pose=(0.0, 0.0, 0.0)) -> WalkState:
        """Start on S cap Z of ``gait`` at z (rad/s), at pose (X [m], Y [m], Theta [rad])."""

    def stride(self, gait: GaitParams, push: Push | None = None) -> StrideOutcome:
        """One stride of ``gait`` from the walker's state; raises GaitFailure on a fall."""
