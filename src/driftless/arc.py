"""Walking-arc data shared by every stage (paper (16)-(18), Section V-B); depends on numpy only.

An action maps (primitive p, reduced state z) to (z_next, dq1, l, s): the next pre-impact state, the
heading change, and the CoM displacement over the stride in polar form in the heading frame at the
start of the stride. A pose (X, Y, Theta) advances as

    X' = X + l cos(Theta + s),  Y' = Y + l sin(Theta + s),  Theta' = Theta + dq1,  z' = z_next.

``ArcMap`` is the signature every action shares, ``(p, Z) -> ArcBatch``: the WAF (17) computed by
the reduced stride maps, NWA (16) and AWAF (18) in ``driftless.arcs``, the analytic stand-in of the
tests.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable, Protocol

import numpy as np

from .errors import DriftlessError


@dataclass(frozen=True)
class ArcBatch:
    """Action outputs for n states: ``z_next`` (n, 2) in rad/s; ``dq1`` (n,) in rad; ``l`` (n,)
    in m; ``s`` (n,) in rad; ``ok`` (n,) bool, False where the robot falls or z left the model's
    domain (the other fields are then NaN or meaningless)."""

    z_next: np.ndarray
    dq1: np.ndarray
    l: np.ndarray
    s: np.ndarray
    ok: np.ndarray

    def __len__(self) -> int:
        return len(self.ok)

    @classmethod
    def concat(cls, batches) -> "ArcBatch":
        """One batch of the given batches, in order.

        Args:
            batches: a non-empty sequence of ArcBatch.
        Returns:
            ArcBatch of total length sum(len(b)).
        """
        batches = list(batches)
        if len(batches) == 1:
            return batches[0]
        return cls(*(np.concatenate([getattr(b, f) for b in batches]) for f in FIELDS))

    def mask(self, keep: np.ndarray) -> "ArcBatch":
        """The same batch with ``ok`` cleared where ``keep`` is False.

        Args:
            keep: (n,) bool.
        Returns:
            ArcBatch with ok = self.ok & keep.
        """
        return ArcBatch(self.z_next, self.dq1, self.l, self.s, self.ok & np.asarray(keep, bool))

    def take(self, index) -> "ArcBatch":
        """The rows ``index`` (a slice, an index array or a bool mask) of every field.

        Args:
            index: anything numpy accepts as a first-axis index.
        Returns:
            ArcBatch of the selected rows.
        """
        return ArcBatch(*(getattr(self, f)[index] for f in FIELDS))

    @classmethod
    def checked(cls, arc: "ArcBatch", n: int, p: int) -> "ArcBatch":
        """An action's output for n states of primitive p as float/bool arrays, shapes checked.

        Args:
            arc: the raw output of an ArcMap.
            n: the number of states it was called with.
            p: the primitive index (for the error message).
        Returns:
            ArcBatch with z_next (n, 2) float, dq1/l/s (n,) float, ok (n,) bool.
        Raises:
            DriftlessError: a field has the wrong length.
        """
        out = cls(z_next=np.asarray(arc.z_next, float).reshape(-1, 2), dq1=np.asarray(arc.dq1, float),
                  l=np.asarray(arc.l, float), s=np.asarray(arc.s, float), ok=np.asarray(arc.ok, bool))
        if any(len(getattr(out, f)) != n for f in FIELDS):
            raise DriftlessError(f"the action for primitive {p} returned arrays of the wrong length "
                                 f"(expected {n})")
        return out


FIELDS = tuple(f.name for f in fields(ArcBatch))

ArcMap = Callable[[int, np.ndarray], ArcBatch]


class ActionModel(Protocol):
    """What the planner and the drift study need of NWA, WAF and AWAF."""

    name: str  # "nwa", "waf" or "awaf"
    primitives: tuple[str, ...]

    def batch(self, p: int, Z: np.ndarray) -> ArcBatch:  # Z: (n, 2)
        """The actions of primitive p at states Z ((n, 2), rad/s), as an ArcBatch of length n."""
        ...


def advance(pose: np.ndarray, arc: ArcBatch) -> np.ndarray:
    """Poses after one stride (the pose update of Section V-B).

    Args:
        pose: (n, 3) or (3,) poses (X [m], Y [m], Theta [rad]).
        arc: the actions applied at them.
    Returns:
        (n, 3) new poses.
    """
    pose = np.atleast_2d(pose)
    X, Y, T = pose[:, 0], pose[:, 1], pose[:, 2]
    return np.column_stack([X + arc.l * np.cos(T + arc.s), Y + arc.l * np.sin(T + arc.s), T + arc.dq1])
