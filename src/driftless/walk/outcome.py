"""What a walker measures: the state between strides, the world frame of a step, and a stride's
outcome (docs/architecture.md §2 for the frames, §9 for the walkers).

Each step's model frame sits at its stance toe; right steps are mirrored, so a model point x is
the world point p + S x (``model.mirror.S_MIRROR``). A stride's outputs (heading change dq1, CoM
displacement dX, dY) are measured in the world: the check on the reduced map's bookkeeping.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..control.surface import to_heading_frame
from ..model.chain import THETA_GRAD
from ..model.mirror import S_MIRROR
from ..model.robot import BipedModel
from .push import Push


@dataclass(frozen=True)
class Frame:
    """A step's model frame in the world: origin at the stance toe, mirrored for right stance."""

    p: np.ndarray
    mirrored: bool

    def point(self, x: np.ndarray) -> np.ndarray:
        """The world point of model point x (m)."""
        return self.p + (S_MIRROR @ x if self.mirrored else x)

    def vector(self, v: np.ndarray) -> np.ndarray:
        """The world vector of model vector v (a velocity, an impulse)."""
        return S_MIRROR @ v if self.mirrored else np.asarray(v, float)

    def yaw(self, model_yaw: float) -> float:
        """The world yaw of a model yaw (rad)."""
        return -model_yaw if self.mirrored else model_yaw


@dataclass
class WalkState:
    """Pre-impact state of the full model and its frame (the state between two strides)."""

    q: np.ndarray
    qd: np.ndarray
    frame: Frame

    @property
    def z(self) -> np.ndarray:
        """The reduced state (q1', theta') (rad/s)."""
        return np.array([self.qd[0], float(THETA_GRAD @ self.qd)])


@dataclass(frozen=True)
class PushRecord:
    """A push as the plant took it: the impulse (world, N s), the CoM velocity just before and just
    after it (world, m/s), the impulse of the ground on the stance foot over the push (world, N s:
    the pin's reaction on the model, the contact forces integrated in MuJoCo), and how long it acted
    (s; 0 for the model's instantaneous impulse). Momentum balance: m (v_after - v_before) =
    impulse + ground_impulse - m g duration e_z."""

    push: Push
    impulse: np.ndarray
    com_velocity_before: np.ndarray
    com_velocity_after: np.ndarray
    ground_impulse: np.ndarray
    duration_s: float


@dataclass
class StrideOutcome:
    """One stride as a walker measured it.

    state: the pre-impact state at the stride's end; z_next: its z; com_start, com_end: the world
    CoM at the stride's start (the impact) and end (m); heading_start, heading_end: the pelvis yaw
    (rad); duration: s; max_abs_y: the largest |y| of the outputs over the stride (hybrid
    invariance); records: (Frame, ``model.simulate.StepRecord``) per phase, with the samples of
    the step (times, q, qd, u, ground force, y); push: the PushRecord of a push taken in the
    stride, or None; impact_error: the largest |qd| difference between the plant's post-impact
    velocity at the stride's first impact and the rigid impact map's (0 on the model, whose impacts
    are the rigid map); plant: the kinematics the samples are drawn with.
    """

    state: WalkState
    z_next: np.ndarray
    com_start: np.ndarray
    com_end: np.ndarray
    heading_start: float
    heading_end: float
    duration: float
    max_abs_y: float
    records: list
    plant: BipedModel = field(repr=False)
    push: PushRecord | None = None
    impact_error: float = 0.0

    @property
    def dq1(self) -> float:
        """Heading change over the stride, wrapped to (-pi, pi]."""
        d = self.heading_end - self.heading_start
        return float(d - 2 * np.pi * np.ceil((d - np.pi) / (2 * np.pi)))

    @property
    def dXY(self) -> np.ndarray:
        """CoM displacement over the stride in the heading frame at its start (m)."""
        return to_heading_frame(self.com_end - self.com_start, self.heading_start)

    @cached_property
    def com_path(self) -> np.ndarray:
        """World CoM at every recorded sample of the stride, (n, 3) in time order (m)."""
        pts = [frame.point(self.plant.com(q)) for frame, rec in self.records for q in rec.q]
        return np.array(pts).reshape(-1, 3)
