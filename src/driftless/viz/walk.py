"""The frames of a recorded walk, for drawing (GIF, MP4 and the 3D page): never a simulation.

From an ``policy.Execution``'s stride outcomes: world positions of the drawn points of the biped
(toes, knees, hips, pelvis, torso top) and of its CoM at every recorded sample, by the plant's own
kinematics, with the time, the stride and the stance side of each sample, and the drift of each
stride's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, DriftlessError
from ..policy import Execution

CHAIN = ("stance_toe", "stance_knee", "stance_hip", "swing_hip", "swing_knee", "swing_toe")


@dataclass(frozen=True)
class WalkFrames:
    """Samples of a walk, in time order (positions in m, world frame, times in s).

    t: (n,) time since the start of the walk; skeleton: (n, 6, 3) the points of ``CHAIN``;
    torso: (n, 2, 3) pelvis and torso top; com: (n, 3) the CoM; stride: (n,) the stride of each
    sample; right_stance: (n,) True where the right leg is the stance leg (the model frame is
    mirrored); strides: strides completed; stride_start: (strides + 1,) the time each stride starts
    (and the last ends); drift_m: (strides,) distance of the executed CoM from the followed plan's
    at the end of each stride; primitives: (strides,) the primitive walked; failure: why the walk
    ended early ("" when it did not).
    """

    t: np.ndarray
    skeleton: np.ndarray
    torso: np.ndarray
    com: np.ndarray
    stride: np.ndarray
    right_stance: np.ndarray
    strides: int
    stride_start: np.ndarray
    drift_m: np.ndarray
    primitives: np.ndarray
    failure: str = ""

    def legs(self) -> tuple[np.ndarray, np.ndarray]:
        """The left and the right leg as (n, 3, 3) toe, knee and hip positions (m).

        Returns:
            (left, right).
        """
        stance, swing = self.skeleton[:, :3], self.skeleton[:, :2:-1]
        r = self.right_stance[:, None, None]
        return np.where(r, swing, stance), np.where(r, stance, swing)


def check_max_strides(max_strides):
    """``--max-strides`` is None or an integer in [1, 100000], else a ConfigError naming it."""
    if max_strides is not None and (isinstance(max_strides, bool) or not isinstance(max_strides, int)
                                    or not 1 <= max_strides <= 100_000):
        raise ConfigError(f"animate: --max-strides must be an integer in [1, 100000], got {max_strides!r}",
                          "--max-strides", max_strides)


def walk_frames(execution: Execution, max_strides: int | None = None, max_keys_per_stride: int | None = None) -> WalkFrames:
    """The drawing samples of a recorded walk.

    Args:
        execution: the walk (its ``outcomes`` hold the samples).
        max_strides: draw only the first strides (None: all).
        max_keys_per_stride: keep at most this many samples a stride, evenly spread (None: all).
    Returns:
        WalkFrames.
    Raises:
        ConfigError: a bad max_strides; DriftlessError: no stride to draw.
    """
    check_max_strides(max_strides)
    outcomes = list(execution.outcomes[:max_strides])
    if not outcomes:
        why = f" (the robot fell in the first stride: {execution.failure})" if execution.fell else ""
        raise DriftlessError(f"the walk has no strides to draw{why}")
    t, skeleton, torso, com, stride, right = [], [], [], [], [], []
    starts, t0 = [0.0], 0.0
    for k, o in enumerate(outcomes):
        samples = [(frame, tk, q) for frame, rec in o.records for tk, q in zip(rec.t, rec.q)]
        if max_keys_per_stride is not None and len(samples) > max_keys_per_stride:
            keep = np.unique(np.linspace(0, len(samples) - 1, max_keys_per_stride).round().astype(int))
            samples = [samples[i] for i in keep]
        for frame, tk, q in samples:
            if t and t0 + tk <= t[-1]:
                continue  # a phase starts where the last one ended
            pos = o.plant.body_positions(q)
            t.append(t0 + tk)
            skeleton.append([frame.point(pos[n]) for n in CHAIN])
            torso.append([frame.point(pos["pelvis"]), frame.point(pos["torso_top"])])
            com.append(frame.point(o.plant.com(q)))
            stride.append(k)
            right.append(frame.mirrored)
        t0 += o.duration
        starts.append(t0)
    n = len(outcomes)
    failure = execution.failure if n == len(execution.outcomes) else ""
    return WalkFrames(np.array(t), np.array(skeleton), np.array(torso), np.array(com), np.array(stride),
                      np.array(right, dtype=bool), n, np.array(starts), np.asarray(execution.drift_m[:n], float),
                      np.asarray(execution.primitives[:n], dtype=np.int64), failure)
