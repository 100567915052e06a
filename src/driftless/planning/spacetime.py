"""Strides against obstacles that move: is the robot's disc clear of every mover where the mover is
while the stride lasts? (docs/architecture.md §10)

A stride of duration T goes from pose p0 at time t0 to p1; its CoM is taken along the chord at
constant speed (the sway margin, added to the robot radius, covers the CoM's swing off the chord,
as in the static planner). It is cut at ``samples`` instants; between two, the CoM moves along a
line and so does the mover's predicted position up to its path's bends, so the CoM relative to
the mover sweeps a segment: its distance to the mover's shape (in closed form for a disk) must
exceed the robot radius plus the sway margin plus, for a mover whose path bends, half the way it
goes between two instants (the most a bend takes it off its chord). What the robot knows of a mover (``[planner] sensing``): ``full``, its motion;
``range``, only a mover within ``sensing_range_m`` of the robot, predicted at the velocity it has
now.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
import shapely.affinity

from .environment import Environment

SENSING = ("full", "range")


@dataclass(frozen=True)
class Prediction:
    """What the robot predicts of one mover: its shape where drawn, and its displacement at any
    time (the true motion, or a constant-velocity extrapolation from a time of sensing)."""

    shape: shapely.Geometry
    motion: object = None  # a planning.motion.Motion (full sensing)
    circle: tuple | None = None  # (x, y, r) when the shape is a disk: distances in closed form
    t_seen: float = 0.0
    offset_seen: np.ndarray | None = None
    velocity_seen: np.ndarray | None = None
    speed: float = 0.0
    linear: bool = False  # its predicted path is a straight line at constant velocity

    def offset(self, t) -> np.ndarray:
        """The predicted displacement (m) at times t (s), (n, 2)."""
        t = np.asarray(t, float)
        if self.motion is not None:
            return self.motion.offset(t)
        return self.offset_seen + (t - self.t_seen)[..., None] * self.velocity_seen


def predict(env: Environment, t: float, xy, sensing: str = "full", sensing_range_m: float = 5.0) -> list[Prediction]:
    """What the robot at ``xy`` knows at time t of the movers (``sensing``, module docstring).

    Args:
        env: the scene; t: now (s); xy: the robot's CoM (m).
        sensing: "full" or "range"; sensing_range_m: how far it sees (m).
    Returns:
        list of Prediction.
    """
    out = []
    for i in env.movers:
        ob, shape = env.obstacles[i], env._shapes[i]
        m = ob.motion
        disk = (*ob.center, ob.radius) if hasattr(ob, "radius") else None
        if sensing == "full":
            out.append(Prediction(shape, m, disk, speed=m.top_speed(), linear=m.kind == "velocity"))
            continue
        off = m.offset(t)
        if shapely.distance(shapely.affinity.translate(shape, *off), shapely.Point(*xy)) > sensing_range_m:
            continue
        v = m.velocity(t)
        out.append(Prediction(shape, None, disk, float(t), off, v, float(np.hypot(*v)), True))
    return out


def strides_clearance(p0: np.ndarray, p1: np.ndarray, t0: np.ndarray, duration: np.ndarray, movers: list[Prediction],
                      required: float, samples: int) -> np.ndarray:
    """How far each stride keeps from the movers beyond what it needs (m; < 0: it would touch one).

    Args:
        p0, p1: (n, 2) stride starts and ends (m); t0: (n,) start times (s); duration: (n,) (s).
        movers: the predictions; required: robot radius plus sway margin (m).
        samples: instants per stride (>= 2).
    Returns:
        (n,) the least, over the stride and the movers, of distance - required - the bend slack
        (module docstring); +inf without movers.
    """
    n = len(p0)
    out = np.full(n, np.inf)
    if not movers or n == 0:
        return out
    s = np.linspace(0.0, 1.0, samples)
    pts = p0[:, None, :] + s[None, :, None] * (p1 - p0)[:, None, :]  # (n, k, 2)
    times = t0[:, None] + s[None, :] * duration[:, None]
    dt = duration / (samples - 1)
    for m in movers:
        q = pts - m.offset(times.ravel()).reshape(n, samples, 2)  # the CoM relative to the mover
        a, b = q[:, :-1].reshape(-1, 2), q[:, 1:].reshape(-1, 2)  # the segments it sweeps
        if m.circle is not None:
            d = _point_segment_distance(np.array(m.circle[:2]), a, b) - m.circle[2]
        else:
            d = shapely.distance(m.shape, shapely.linestrings(np.stack([a, b], axis=1)))
        slack = 0.0 if m.linear else 0.5 * dt * m.speed
        out = np.minimum(out, d.reshape(n, samples - 1).min(axis=1) - required - slack)
    return out


def _point_segment_distance(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) from the point c to each segment a[i]-b[i] ((n, 2) each)."""
    ab, ac = b - a, c - a
    f = np.clip(np.einsum("ij,ij->i", ac, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    return np.hypot(*(a + f[:, None] * ab - c).T)
