"""Strides against obstacles that move: is the robot's disc clear of every mover where the mover is
while the stride lasts? (docs/architecture.md §10)

A stride of duration T goes from pose p0 at time t0 to p1; its CoM is taken along the chord at
constant speed (the sway margin, added to the robot radius, covers the CoM's swing off the chord,
as in the static planner). It is sampled at ``samples`` instants; at each, the distance from the
CoM to the mover's shape where the mover is predicted to be then must exceed the robot radius
plus the sway margin plus half the relative motion between two samples (so nothing passes
between them). What the robot knows of a mover (``[planner] sensing``): ``full``, its motion;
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
            out.append(Prediction(shape, m, speed=m.top_speed(), circle=disk))
            continue
        off = m.offset(t)
        if shapely.distance(shapely.affinity.translate(shape, *off), shapely.Point(*xy)) > sensing_range_m:
            continue
        v = m.velocity(t)
        out.append(Prediction(shape, None, disk, float(t), off, v, float(np.hypot(*v))))
    return out


def strides_clearance(p0: np.ndarray, p1: np.ndarray, t0: np.ndarray, duration: np.ndarray, movers: list[Prediction],
                      required: float, samples: int) -> np.ndarray:
    """How far each stride keeps from the movers beyond what it needs (m; < 0: it would touch one).

    Args:
        p0, p1: (n, 2) stride starts and ends (m); t0: (n,) start times (s); duration: (n,) (s).
        movers: the predictions; required: robot radius plus sway margin (m).
        samples: instants per stride (>= 2).
    Returns:
        (n,) the least, over samples and movers, of distance - required - half the relative
        motion between samples; +inf without movers.
    """
    n = len(p0)
    out = np.full(n, np.inf)
    if not movers or n == 0:
        return out
    s = np.linspace(0.0, 1.0, samples)
    pts = p0[:, None, :] + s[None, :, None] * (p1 - p0)[:, None, :]  # (n, k, 2)
    times = t0[:, None] + s[None, :] * duration[:, None]
    dt = duration / (samples - 1)
    v_robot = np.linalg.norm(p1 - p0, axis=1) / np.maximum(duration, 1e-9)
    for m in movers:
        off = m.offset(times.ravel()).reshape(n, samples, 2)
        q = (pts - off).reshape(-1, 2)
        if m.circle is not None:
            d = (np.hypot(q[:, 0] - m.circle[0], q[:, 1] - m.circle[1]) - m.circle[2]).reshape(n, samples)
        else:
            d = shapely.distance(m.shape, shapely.points(q)).reshape(n, samples)
            inside = shapely.contains_xy(m.shape, q[:, 0], q[:, 1]).reshape(n, samples)
            d = np.where(inside, -d, d)
        slack = 0.5 * dt * (v_robot + m.speed)
        out = np.minimum(out, np.min(d, axis=1) - required - slack)
    return out
