"""The frames of a plan executed on the full-order model, for drawing (GIF, MP4 and the 3D page).

One simulation, sampled ``n_samples`` times per phase, gives world positions of the drawn points of
the biped (toes, knees, hips, pelvis, torso top) and of its CoM at every sample, with the time, the
stride and the stance side of each sample, and the drift of each stride's end from the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.full_order import FullOrderModel, replay_full
from ..errors import ConfigError, DriftlessError, GaitFailure

CHAIN = ("stance_toe", "stance_knee", "stance_hip", "swing_hip", "swing_knee", "swing_toe")


@dataclass(frozen=True)
class WalkFrames:
    """Samples of an executed plan, in time order (positions in m, world frame, times in s).

    t: (n,) time since the start of the walk; skeleton: (n, 6, 3) the points of ``CHAIN``;
    torso: (n, 2, 3) pelvis and torso top; com: (n, 3) the CoM; stride: (n,) the stride of each
    sample; right_stance: (n,) True where the right leg is the stance leg (the model frame is
    mirrored); strides: strides completed; stride_start: (strides + 1,) the time each stride starts
    (and the last ends); drift_m: (strides,) distance of the executed CoM from the plan's at the
    end of each stride; failure: why the walk ended early ("" when it did not).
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
    failure: str = ""

    def legs(self) -> tuple[np.ndarray, np.ndarray]:
        """The left and the right leg as (n, 3, 3) toe, knee and hip positions (m).

        Returns:
            (left, right).
        """
        stance, swing = self.skeleton[:, :3], self.skeleton[:, :2:-1]
        r = self.right_stance[:, None, None]
        return np.where(r, swing, stance), np.where(r, stance, swing)


def walk_frames(fo: FullOrderModel, gaits, plan, max_strides: int | None = None) -> WalkFrames:
    """Simulate the plan on the full-order model and sample it for drawing.

    Args:
        fo: the full-order closed loop (its n_samples sets the samples per phase).
        gaits: the library's gaits, indexed by primitive.
        plan: the Plan.
        max_strides: simulate only the first strides (None: all).
    Returns:
        WalkFrames (a fall after the first stride ends it early, with ``failure`` set).
    Raises:
        ConfigError: max_strides is not an integer in [1, 100000];
        DriftlessError: no stride to draw, or a fall in the first stride.
    """
    if max_strides is not None and (isinstance(max_strides, bool) or not isinstance(max_strides, int)
                                    or not 1 <= max_strides <= 100_000):
        raise ConfigError(f"animate: --max-strides must be an integer in [1, 100000], got {max_strides!r}",
                          "--max-strides", max_strides)
    prims = list(plan.primitives[:max_strides])
    if not prims:
        raise DriftlessError("the plan has no strides to animate")
    t, skeleton, torso, com, stride, right = [], [], [], [], [], []
    starts, drift, failure, t0 = [0.0], [], "", 0.0
    try:
        for k, p, o in replay_full(fo, gaits, prims, plan.z[0], plan.poses[0]):
            for frame, rec in o.records:
                for tk, q in zip(rec.t, rec.q):
                    if t and t0 + tk <= t[-1]:
                        continue  # a phase starts where the last one ended
                    pos = fo.model.body_positions(q)
                    t.append(t0 + tk)
                    skeleton.append([frame.point(pos[n]) for n in CHAIN])
                    torso.append([frame.point(pos["pelvis"]), frame.point(pos["torso_top"])])
                    com.append(frame.point(fo.model.com(q)))
                    stride.append(k)
                    right.append(frame.mirrored)
            t0 += o.duration
            starts.append(t0)
            drift.append(float(np.linalg.norm(o.com_end[:2] - plan.poses[k + 1, :2])))
    except GaitFailure as exc:
        if not drift:
            raise DriftlessError(f"the robot falls in the first stride of the plan ({exc}); nothing to animate") from None
        failure = str(exc)
        keep = np.array(stride) < len(drift)
        t, skeleton, torso, com, stride, right = ([x for x, k in zip(a, keep) if k]
                                                  for a in (t, skeleton, torso, com, stride, right))
    return WalkFrames(np.array(t), np.array(skeleton), np.array(torso), np.array(com), np.array(stride),
                      np.array(right, dtype=bool), len(drift), np.array(starts), np.array(drift), failure)
