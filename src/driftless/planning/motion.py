"""How an obstacle moves: rigidly, its reference point (a circle's centre, a polygon's centroid) on
a path in time (docs/architecture.md §10).

Three kinds, each a ``[obstacles.motion]`` table of an environment file:

- ``type = "velocity"``: ``velocity = [vx, vy]`` (m/s) from where the obstacle is drawn, for ever;
- ``type = "waypoints"``: ``points`` (at least two, m) walked in order at ``speed`` (m/s), back to
  the first and round again (``loop = true``, the default) or to and fro (``loop = false``);
- ``type = "pedestrian"``: a seeded random walker: ``speed`` (m/s), a start ``heading_deg``, a
  heading that wanders by ``heading_noise_deg`` per square-root second (a random walk), turning
  back from the environment's bounds; ``seed`` and the trial's seed draw its wandering.

A trial's seed may also draw each mover's speed within ``speed_range`` (m/s) and its start along
its path (``start_range_s``: how far along, in seconds, it is at t = 0). Every mover is sampled
at ``SAMPLE_S`` over ``horizon_s`` and interpolated linearly between samples.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ConfigError
from ..schema import Section, bounded, load_dataclass, required

SPEED_MAX = 10.0  # m/s: faster than any person; a mover above it is a mistake
COORD_MAX = 1e6  # m, as an environment's coordinates
SAMPLE_S = 0.05  # s between the samples of a mover's path
HORIZON_S = 1000.0  # s of motion sampled (a walk of about 500 strides)
KINDS = ("velocity", "waypoints", "pedestrian")


@dataclass(frozen=True)
class _Velocity(Section):
    type: str = required()
    velocity: tuple[float, float] = required(-SPEED_MAX, SPEED_MAX)
    speed_range: tuple[float, ...] = bounded((), 0.0, SPEED_MAX)
    start_range_s: tuple[float, ...] = bounded((), 0.0, HORIZON_S)


@dataclass(frozen=True)
class _Waypoints(Section):
    type: str = required()
    points: tuple[tuple[float, float], ...] = required(-COORD_MAX, COORD_MAX)
    speed: float = required(0.0, SPEED_MAX, lo_open=True)
    loop: bool = True
    speed_range: tuple[float, ...] = bounded((), 0.0, SPEED_MAX)
    start_range_s: tuple[float, ...] = bounded((), 0.0, HORIZON_S)

    def check(self, prefix: str = ""):
        """At least two waypoints, not all at one place.

        Args:
            prefix: prepended to field names in messages.
        """
        if len(self.points) < 2:
            raise ConfigError(f"{prefix}points: a path needs at least two waypoints, got {len(self.points)}",
                              prefix + "points", self.points)
        if np.allclose(np.asarray(self.points), self.points[0]):
            raise ConfigError(f"{prefix}points: the waypoints are all at one place", prefix + "points", self.points)


@dataclass(frozen=True)
class _Pedestrian(Section):
    type: str = required()
    speed: float = required(0.0, SPEED_MAX, lo_open=True)
    heading_deg: float = bounded(0.0, -360.0, 360.0)
    heading_noise_deg: float = bounded(20.0, 0.0, 360.0)
    seed: int = bounded(0, 0, 2 ** 32 - 1)
    speed_range: tuple[float, ...] = bounded((), 0.0, SPEED_MAX)
    start_range_s: tuple[float, ...] = bounded((), 0.0, HORIZON_S)


_TABLES = {"velocity": _Velocity, "waypoints": _Waypoints, "pedestrian": _Pedestrian}


def _ranges(t, prefix):
    for name in ("speed_range", "start_range_s"):
        r = getattr(t, name)
        if r and (len(r) != 2 or not r[0] <= r[1]):
            raise ConfigError(f"{prefix}{name}: expected [low, high] with low <= high, got {list(r)}", prefix + name, r)


@dataclass(frozen=True, eq=False)
class Motion:
    """A mover's path, from its checked table: ``offset(t)`` is the displacement (m) of the
    obstacle from where it is drawn at time t (s). The path is sampled on first use, every
    ``SAMPLE_S`` over ``HORIZON_S``, and interpolated linearly; only the table travels when the
    environment is sent to another process."""

    table: dict
    origin: tuple[float, float]
    bounds: tuple[float, float, float, float]
    index: int = 0
    trial_seed: int | None = None

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "offsets"}

    @cached_property
    def offsets(self) -> np.ndarray:
        """(n, 2) displacements at the times SAMPLE_S * k (m)."""
        return _path(self.table, np.asarray(self.origin, float), self.bounds, self.index, self.trial_seed)

    @property
    def kind(self) -> str:
        """velocity, waypoints or pedestrian."""
        return self.table["type"]

    def offset(self, t) -> np.ndarray:
        """The displacement (m) at times t (s, scalar or array; held at the horizon's end).

        Returns:
            (2,) or (n, 2).
        """
        t = np.asarray(t, float)
        k = np.clip(t / SAMPLE_S, 0.0, len(self.offsets) - 1.000001)
        i = np.floor(k).astype(int)
        f = (k - i)[..., None]
        return self.offsets[i] * (1 - f) + self.offsets[i + 1] * f

    def velocity(self, t) -> np.ndarray:
        """The velocity (m/s) at time t, from the path's samples about it."""
        t = np.asarray(t, float)
        return (self.offset(t + SAMPLE_S) - self.offset(np.maximum(t - SAMPLE_S, 0.0))) / (
            t + SAMPLE_S - np.maximum(t - SAMPLE_S, 0.0))[..., None]

    def top_speed(self) -> float:
        """The largest speed along the sampled path (m/s)."""
        return float(np.max(np.linalg.norm(np.diff(self.offsets, axis=0), axis=1)) / SAMPLE_S)

    def to_dict(self) -> dict:
        """The table it was read from (an environment file's)."""
        return dict(self.table)

    def at_speed(self, speed: float) -> "Motion":
        """The same path walked at ``speed`` (m/s) whatever the trial (its ``speed_range`` [v, v]).

        Raises:
            ConfigError: a speed outside (0, SPEED_MAX], or a still velocity mover (no direction).
        """
        table = dict(self.table) | {"speed_range": [float(speed), float(speed)]}
        if not 0.0 < float(speed) <= SPEED_MAX:
            raise ConfigError(f"speed: expected a speed in (0, {SPEED_MAX:g}] m/s, got {speed!r}", "speed", speed)
        check_motion(table, "motion")
        return dataclasses.replace(self, table=table)

    def reseeded(self, trial_seed: int | None) -> "Motion":
        """The same motion as a trial with ``trial_seed`` draws it."""
        return dataclasses.replace(self, trial_seed=trial_seed)


def check_motion(table, name: str):
    """The motion table, checked (one ConfigError naming the field).

    Args:
        table: a ``motion`` table; name: how messages name it (e.g. "obstacles[2].motion").
    Returns:
        The checked settings (a Section of its kind).
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{name}: expected a table, got {table!r}", name, table)
    kind = table.get("type")
    if kind not in KINDS:
        raise ConfigError(f"{name}.type: expected one of {', '.join(KINDS)}, got {kind!r}", f"{name}.type", kind)
    t = load_dataclass(_TABLES[kind], table, f"{name}.")
    _ranges(t, f"{name}.")
    if kind == "velocity" and t.speed_range and not np.any(np.asarray(t.velocity)):
        raise ConfigError(f"{name}.speed_range: a mover with no velocity has no direction to scale", f"{name}.speed_range")
    return t


def _path(table: dict, origin: np.ndarray, bounds, index: int, trial_seed: int | None) -> np.ndarray:
    """The sampled offsets of a checked motion table (``Motion.offsets``)."""
    t = check_motion(table, "motion")
    kind = table["type"]
    seed = [int(getattr(t, "seed", 0)), int(index)] + ([] if trial_seed is None else [int(trial_seed)])
    rng = np.random.default_rng(seed)
    drawn = trial_seed is not None
    speed = _speed(t)
    if t.speed_range:
        speed = float(rng.uniform(*t.speed_range)) if drawn else t.speed_range[0]
    start = 0.0
    if t.start_range_s:
        start = float(rng.uniform(*t.start_range_s)) if drawn else t.start_range_s[0]
    n = int(HORIZON_S / SAMPLE_S) + 1
    times = SAMPLE_S * np.arange(n) + start
    if kind == "velocity":
        v = np.asarray(t.velocity, float)
        norm = float(np.hypot(*v))
        return times[:, None] * (v * (speed / norm) if norm > 0 else v)[None, :]
    if kind == "waypoints":
        return _along(np.asarray(t.points, float), speed, times, t.loop) - origin
    return _wander(origin, speed, math.radians(t.heading_deg), math.radians(t.heading_noise_deg), bounds, n,
                   rng, int(round(start / SAMPLE_S))) - origin


def _speed(t) -> float:
    return float(np.hypot(*t.velocity)) if isinstance(t, _Velocity) else float(t.speed)


def _along(points: np.ndarray, speed: float, times: np.ndarray, loop: bool) -> np.ndarray:
    """Positions on the polyline through ``points`` at ``speed`` (m/s), at ``times`` (s): round
    and round (``loop``) or to and fro."""
    pts = np.vstack([points, points[:1]]) if loop else points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    s = speed * times
    s = np.mod(s, total) if loop else total - np.abs(np.mod(s, 2 * total) - total)
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    f = ((s - cum[i]) / np.where(seg[i] > 0, seg[i], 1.0))[:, None]
    return pts[i] * (1 - f) + pts[i + 1] * f


def _wander(origin, speed, heading, noise, bounds, n, rng, skip) -> np.ndarray:
    """A random walker's positions from ``origin``: ``skip`` samples before t = 0, then n, its
    heading a random walk, turned back (mirrored) where a step would leave the bounds."""
    xmin, xmax, ymin, ymax = bounds
    dh = rng.normal(0.0, noise * math.sqrt(SAMPLE_S), n + skip)
    p, h = np.asarray(origin, float).copy(), heading
    out = np.empty((n + skip, 2))
    for k in range(n + skip):
        out[k] = p
        c, s = math.cos(h), math.sin(h)
        if not xmin < p[0] + speed * SAMPLE_S * c < xmax:
            h, c = math.pi - h, -c
        if not ymin < p[1] + speed * SAMPLE_S * s < ymax:
            h, s = -h, -s
        p = p + speed * SAMPLE_S * np.array([c, s])
        h += dh[k]
    return out[skip:]
