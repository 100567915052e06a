"""Planning environments (paper Section V-B, Fig. 5): bounds, obstacles, start pose and goal region.

An environment is a TOML file::

    name = "fig5"
    bounds = [-5.0, 30.0, -8.0, 28.0]      # xmin, xmax, ymin, ymax in metres
    robot_radius = 0.3
    [start]
    x = 0.0
    y = 0.0
    heading_deg = -90.0
    [goal]
    x = 25.0
    y = 22.0
    tolerance = 0.5                          # gamma
    [[obstacles]]
    type = "polygon"
    points = [[2.0, 1.0], [4.0, 1.0], [4.0, 6.0], [2.0, 6.0]]
    [[obstacles]]
    type = "circle"
    center = [10.0, 10.0]
    radius = 1.5

An obstacle may move (``[obstacles.motion]``, ``planning.motion``): rigidly, its centre or centroid
on a path in time. The planners of static scenes see the standing obstacles only (``blocked``,
``solid``); ``at(t)`` is the scene at a time, ``clearance_at`` judges a walk against the obstacles
where they are when it passes.

The bounds are walls: the free space is the set of CoM positions at least ``robot_radius`` inside the
bounds and outside every obstacle inflated by ``robot_radius``. Every problem found while loading is
a ConfigError naming the field. Every number has a declared range (``schema``): coordinates within
``COORD_MAX_M`` of the origin (there float64 resolves 1.2e-10 m, far below the AWAF fits' 1e-8 m per
stride; farther out a plan would carry rounding of the fits' size), lengths positive, and the start
heading within ``HEADING_MAX_DEG``, reduced to (-180, 180] degrees.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
import shapely.affinity

from ..errors import ConfigError
from ..schema import Section, load_dataclass, read_toml, required
from .motion import Motion, check_motion

COORD_MAX_M = 1e6  # |x|, |y| of every point of an environment (m)
HEADING_MAX_DEG = 1e4  # |heading_deg| of the start; reduced to (-180, 180]
NAME_MAX = 200  # characters of an environment's name


def _positive(value: float, name: str):
    if not value > 0:
        raise ConfigError(f"{name}: must be positive, got {value!r}", name, value)


@dataclass(frozen=True)
class _Start(Section):
    """``[start]``: the start CoM (m) and heading (deg)."""

    x: float = required(-COORD_MAX_M, COORD_MAX_M)
    y: float = required(-COORD_MAX_M, COORD_MAX_M)
    heading_deg: float = required(-HEADING_MAX_DEG, HEADING_MAX_DEG)


@dataclass(frozen=True)
class _Goal(Section):
    """``[goal]``: the goal CoM (m) and gamma, the goal region's radius (m)."""

    x: float = required(-COORD_MAX_M, COORD_MAX_M)
    y: float = required(-COORD_MAX_M, COORD_MAX_M)
    tolerance: float = required(0.0, COORD_MAX_M, lo_open=True)


@dataclass(frozen=True)
class _Polygon(Section):
    """``type = "polygon"``: its vertices (m), and how it moves (``planning.motion``)."""

    type: str = required()
    points: tuple[tuple[float, float], ...] = required(-COORD_MAX_M, COORD_MAX_M)
    motion: dict | None = None


@dataclass(frozen=True)
class _Circle(Section):
    """``type = "circle"``: its centre and radius (m), and how it moves (``planning.motion``)."""

    type: str = required()
    center: tuple[float, float] = required(-COORD_MAX_M, COORD_MAX_M)
    radius: float = required(0.0, COORD_MAX_M, lo_open=True)
    motion: dict | None = None


@dataclass(frozen=True)
class _File(Section):
    """An environment file's top level (the obstacles are read by their type)."""

    name: str = required()
    bounds: tuple[float, float, float, float] = required(-COORD_MAX_M, COORD_MAX_M)
    robot_radius: float = required(0.0, COORD_MAX_M, lo_open=True)
    start: _Start = required()
    goal: _Goal = required()
    obstacles: tuple[dict, ...] = ()

    def check(self, prefix: str = ""):
        """A name of 1 to NAME_MAX characters.

        Args:
            prefix: prepended to field names in messages.
        """
        if not self.name or len(self.name) > NAME_MAX or not self.name.isprintable():
            raise ConfigError(f"{prefix}name: expected a printable name of 1 to {NAME_MAX} characters, got "
                              f"{self.name[:40]!r}{'...' if len(self.name) > 40 else ''}", prefix + "name")


@dataclass(frozen=True)
class PolygonObstacle:
    """A polygonal obstacle (``type = "polygon"`` in an environment file).

    Args:
        points: vertices (x, y) in metres, world frame, in order; checked by ``shape``.
        motion: how it moves (``planning.motion.Motion``; its displacement from here), or None.
    """

    points: tuple[tuple[float, float], ...]
    motion: Motion | None = field(default=None, compare=False)

    @property
    def reference(self) -> tuple[float, float]:
        """The point a motion moves: the centroid (m)."""
        c = shapely.Polygon(self.points).centroid
        return float(c.x), float(c.y)

    def shape(self, name: str = "obstacle") -> shapely.Polygon:
        """The polygon, checked: at least 3 points, non-zero area, no self-intersection.

        Args:
            name: how error messages name the obstacle (e.g. "obstacles[2]").

        Returns:
            The shapely Polygon (metres, not inflated).

        Raises:
            ConfigError: fewer than 3 points, zero area or a self-intersecting polygon.
        """
        if len(self.points) < 3:
            raise ConfigError(f"{name}.points: a polygon needs at least 3 points, got "
                              f"{len(self.points)}", f"{name}.points", self.points)
        poly = shapely.Polygon(self.points)
        if not shapely.MultiPoint(self.points).convex_hull.area > 0:
            raise ConfigError(f"{name}.points: polygon has zero area", f"{name}.points", self.points)
        if not poly.is_valid:
            raise ConfigError(f"{name}.points: polygon is self-intersecting "
                              f"({shapely.is_valid_reason(poly)})", f"{name}.points", self.points)
        return poly

    def to_dict(self) -> dict:
        """The obstacle as in an environment file.

        Returns:
            {"type": "polygon", "points": [[x, y], ...], "motion": {...}} (metres; no motion key
            when it stands still).
        """
        return {"type": "polygon", "points": [list(p) for p in self.points]} | _motion_dict(self)


@dataclass(frozen=True)
class CircleObstacle:
    """A circular obstacle (``type = "circle"`` in an environment file).

    Args:
        center: centre (x, y), metres, world frame.
        radius: radius, metres; must be positive (checked by ``shape``).
        motion: how it moves (``planning.motion.Motion``; its displacement from here), or None.
    """

    center: tuple[float, float]
    radius: float
    motion: Motion | None = field(default=None, compare=False)

    @property
    def reference(self) -> tuple[float, float]:
        """The point a motion moves: the centre (m)."""
        return tuple(self.center)

    def shape(self, name: str = "obstacle") -> shapely.Polygon:
        """The disk as a polygon (32 segments per quarter circle).

        Args:
            name: how error messages name the obstacle (e.g. "obstacles[2]").

        Returns:
            The shapely Polygon (metres, not inflated).

        Raises:
            ConfigError: the radius is not positive.
        """
        _positive(self.radius, f"{name}.radius")
        return shapely.Point(self.center).buffer(self.radius, quad_segs=32)

    def to_dict(self) -> dict:
        """The obstacle as in an environment file.

        Returns:
            {"type": "circle", "center": [x, y], "radius": r, "motion": {...}} (metres; no motion
            key when it stands still).
        """
        return {"type": "circle", "center": list(self.center), "radius": self.radius} | _motion_dict(self)


Obstacle = PolygonObstacle | CircleObstacle


def _motion_dict(ob) -> dict:
    return {} if ob.motion is None else {"motion": ob.motion.to_dict()}


def moved(ob: Obstacle, offset) -> Obstacle:
    """The obstacle displaced by ``offset`` (m), standing still there."""
    dx, dy = float(offset[0]), float(offset[1])
    if isinstance(ob, CircleObstacle):
        return CircleObstacle((ob.center[0] + dx, ob.center[1] + dy), ob.radius)
    return PolygonObstacle(tuple((x + dx, y + dy) for x, y in ob.points))


def _obstacle(table, name: str, index: int, bounds, trial_seed) -> Obstacle:
    if not isinstance(table, dict):
        raise ConfigError(f"{name}: expected a table, got {table!r}", name, table)
    if "type" not in table:
        raise ConfigError(f"{name}.type: missing key", f"{name}.type")
    kind = table["type"]
    if kind == "polygon":
        t = load_dataclass(_Polygon, table, f"{name}.")
        ob = PolygonObstacle(tuple(tuple(float(v) for v in p) for p in t.points))
    elif kind == "circle":
        t = load_dataclass(_Circle, table, f"{name}.")
        ob = CircleObstacle(tuple(float(v) for v in t.center), float(t.radius))
    else:
        raise ConfigError(f"{name}.type: unknown obstacle type {kind!r} (known: circle, polygon)",
                          f"{name}.type", kind)
    if t.motion is None:
        return ob
    check_motion(t.motion, f"{name}.motion")
    if isinstance(ob, PolygonObstacle):
        ob.shape(name)  # a valid polygon has a centroid to move
    motion = Motion(dict(t.motion), ob.reference, tuple(bounds), index, trial_seed)
    return dataclasses.replace(ob, motion=motion)


def _reduced_deg(h: float) -> float:
    """A heading in (-180, 180] degrees (one inside is returned as it is)."""
    return h if -180.0 < h <= 180.0 else h - 360.0 * math.ceil((h - 180.0) / 360.0)


@dataclass(frozen=True)
class Environment:
    """A validated planning environment (paper Section V-B); lengths in metres, world frame.

    The free space is the set of CoM positions at least ``robot_radius`` inside the bounds and
    outside every obstacle inflated by ``robot_radius``. ``inflated`` (the inflated obstacles),
    ``blocked`` (their union) and ``solid`` (the union of the obstacles themselves) are derived at
    construction.

    Args:
        name: a non-empty name.
        bounds: (xmin, xmax, ymin, ymax), metres.
        robot_radius: clearance kept from walls and obstacles, metres, > 0.
        start: start CoM position (X, Y), metres; must be free.
        heading_deg: start heading Theta, degrees from the world X axis.
        goal: goal CoM position (X, Y), metres; must be free.
        tolerance: gamma, the radius of the goal region, metres, > 0.
        obstacles: PolygonObstacle and CircleObstacle entries.

    Raises:
        ConfigError: on any inconsistency (empty bounds, no room for the robot, start or goal
            outside the free space, an invalid obstacle).
    """

    name: str
    bounds: tuple[float, float, float, float]  # xmin, xmax, ymin, ymax
    robot_radius: float
    start: tuple[float, float]
    heading_deg: float
    goal: tuple[float, float]
    tolerance: float  # gamma
    obstacles: tuple[Obstacle, ...] = ()
    inflated: tuple[shapely.Geometry, ...] = field(init=False, repr=False, compare=False)
    blocked: shapely.Geometry = field(init=False, repr=False, compare=False)
    solid: shapely.Geometry = field(init=False, repr=False, compare=False)  # the obstacles, not inflated
    _shapes: tuple = field(init=False, repr=False, compare=False)  # each obstacle's shape where it is drawn

    def __post_init__(self):
        xmin, xmax, ymin, ymax = self.bounds
        if not (xmin < xmax and ymin < ymax):
            raise ConfigError(f"bounds: need xmin < xmax and ymin < ymax, got {list(self.bounds)}",
                              "bounds", self.bounds)
        _positive(self.robot_radius, "robot_radius")
        if not 2 * self.robot_radius < min(xmax - xmin, ymax - ymin):
            raise ConfigError(f"robot_radius: {self.robot_radius} leaves no room inside the bounds "
                              f"{list(self.bounds)}", "robot_radius", self.robot_radius)
        _positive(self.tolerance, "goal.tolerance")
        shapes = [o.shape(f"obstacles[{i}]") for i, o in enumerate(self.obstacles)]
        at0 = [g if o.motion is None else shapely.affinity.translate(g, *o.motion.offset(0.0))
               for g, o in zip(shapes, self.obstacles)]
        inflated = tuple(g.buffer(self.robot_radius, quad_segs=16) for g in at0)
        still = [g for g, o in zip(shapes, self.obstacles) if o.motion is None]
        blocked = shapely.union_all([g.buffer(self.robot_radius, quad_segs=16) for g in still])
        shapely.prepare(blocked)
        object.__setattr__(self, "inflated", inflated)  # (movers where they are at t = 0)
        object.__setattr__(self, "blocked", blocked)  # the standing obstacles only
        object.__setattr__(self, "solid", shapely.union_all(still))
        object.__setattr__(self, "_shapes", tuple(shapes))
        for what, (x, y) in (("start", self.start), ("goal", self.goal)):
            if not self._in_bounds(np.array([x, y])):
                raise ConfigError(f"{what}: ({x}, {y}) lies outside the bounds {list(self.bounds)} "
                                  f"shrunk by robot_radius {self.robot_radius}", what, (x, y))
            for i, (g, o) in enumerate(zip(inflated, self.obstacles)):
                if (o.motion is None or what == "start") and g.intersects(shapely.Point(x, y)):
                    moving = " (a moving obstacle that starts on the robot)" if o.motion is not None else ""
                    raise ConfigError(f"{what}: ({x}, {y}) lies inside obstacles[{i}] inflated by "
                                      f"robot_radius {self.robot_radius}{moving}", what, (x, y))

    def __getstate__(self):
        """Only the fields travel (to a sweep's worker); the shapes are derived again there."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)
        self.__post_init__()

    @property
    def movers(self) -> tuple[int, ...]:
        """The indices of the obstacles that move."""
        return tuple(i for i, o in enumerate(self.obstacles) if o.motion is not None)

    def at(self, t: float) -> "Environment":
        """The scene at time t (s): every mover standing where it is then.

        Args:
            t: seconds since the walk's start.
        Returns:
            Environment with no movers.
        """
        if not self.movers:
            return self
        obs = tuple(o if o.motion is None else moved(o, o.motion.offset(t)) for o in self.obstacles)
        return dataclasses.replace(self, obstacles=obs)

    def reseeded(self, trial_seed: int | None) -> "Environment":
        """The same scene with its movers drawn as the trial ``trial_seed`` draws them (their
        speeds, starts and wandering: ``planning.motion``)."""
        obs = tuple(o if o.motion is None else dataclasses.replace(o, motion=o.motion.reseeded(trial_seed))
                    for o in self.obstacles)
        return dataclasses.replace(self, obstacles=obs)

    def with_mover_speed(self, speed: float) -> "Environment":
        """The same scene with every mover walking its path at ``speed`` (m/s; ``Motion.at_speed``)."""
        obs = tuple(o if o.motion is None else dataclasses.replace(o, motion=o.motion.at_speed(speed))
                    for o in self.obstacles)
        return dataclasses.replace(self, obstacles=obs)

    def with_movers(self, count: int) -> "Environment":
        """The same scene with its first ``count`` movers only (every standing obstacle kept).

        Raises:
            ConfigError: ``count`` is not in 0..len(movers).
        """
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 0 <= count <= len(self.movers):
            raise ConfigError(f"{self.name}: movers: expected a count in 0..{len(self.movers)}, got {count!r}",
                              "movers", count)
        drop = set(self.movers[count:])
        return dataclasses.replace(self, obstacles=tuple(o for i, o in enumerate(self.obstacles) if i not in drop))

    def clearance_at(self, xy: np.ndarray, t: np.ndarray) -> np.ndarray:
        """How far each point xy[i] keeps from the walls and every obstacle where it is at time
        t[i], beyond the robot radius (m; < 0: a collision).

        Args:
            xy: (n, 2) points (m); t: (n,) times (s).
        Returns:
            (n,) metres.
        """
        xy, t = np.atleast_2d(np.asarray(xy, float)), np.atleast_1d(np.asarray(t, float))
        xmin, xmax, ymin, ymax = self.bounds
        d = np.minimum.reduce([xy[:, 0] - xmin, xmax - xy[:, 0], xy[:, 1] - ymin, ymax - xy[:, 1]])
        for g, o in zip(self._shapes, self.obstacles):
            q = xy if o.motion is None else xy - o.motion.offset(t)
            inside = shapely.contains_xy(g, q[:, 0], q[:, 1])
            dist = shapely.distance(g, shapely.points(q))
            d = np.minimum(d, np.where(inside, -dist, dist))
        return d - self.robot_radius

    @property
    def start_pose(self) -> np.ndarray:
        """The start pose of the planner's root node.

        Returns:
            Array (3,): (X, Y) in metres and the heading Theta in radians.
        """
        return np.array([*self.start, math.radians(self.heading_deg)])

    @property
    def free_bounds(self) -> tuple[float, float, float, float]:
        """The bounds shrunk by the robot radius: where the CoM may go.

        Returns:
            (xmin, xmax, ymin, ymax), metres.
        """
        xmin, xmax, ymin, ymax = self.bounds
        r = self.robot_radius
        return xmin + r, xmax - r, ymin + r, ymax - r

    def _in_bounds(self, xy: np.ndarray) -> np.ndarray:
        """Whether the points ``xy`` (..., 2) lie in ``free_bounds``."""
        xmin, xmax, ymin, ymax = self.free_bounds
        x, y = xy[..., 0], xy[..., 1]
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def points_free(self, xy: np.ndarray) -> np.ndarray:
        """Free-space test of CoM positions.

        Args:
            xy: points (n, 2) or (2,), metres.

        Returns:
            Bool array (n,): inside ``free_bounds`` and outside every inflated obstacle.
        """
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        return self._in_bounds(xy) & ~shapely.intersects_xy(self.blocked, xy[:, 0], xy[:, 1])

    def point_free(self, x: float, y: float) -> bool:
        """Free-space test of one CoM position.

        Args:
            x: X, metres.
            y: Y, metres.

        Returns:
            True iff (x, y) lies in the free space.
        """
        return bool(self.points_free(np.array([[x, y]]))[0])

    def segments_free(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Whether each straight segment p[i]-q[i] lies wholly in free space (the RRT's edge test).

        Args:
            p: segment starts, (n, 2) or (2,), metres.
            q: segment ends, (n, 2) or (2,), metres.

        Returns:
            Bool array (n,).
        """
        p, q = np.atleast_2d(p), np.atleast_2d(q)
        ends = np.empty((max(len(p), len(q)), 2, 2))
        ends[:, 0], ends[:, 1] = p, q
        # the bounds are convex: both ends inside means the whole segment is inside
        inside = self._in_bounds(ends).all(axis=1)
        return inside & ~shapely.intersects(self.blocked, shapely.linestrings(ends))

    def segments_clearance(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """How far each straight segment p[i]-q[i] keeps from the obstacles and walls, beyond the
        robot radius: > 0 in free space with room to spare, < 0 inside the margin. A segment that
        touches an obstacle or a wall scores its end point's depth inside it, -robot_radius -
        depth, so that strides that lead out of an obstacle rank above strides that lead in (a
        measure to choose a stride by when none is free).

        Args:
            p: segment starts, (n, 2) or (2,), metres.
            q: segment ends, (n, 2) or (2,), metres.

        Returns:
            Array (n,), metres.
        """
        p, q = np.atleast_2d(np.asarray(p, float)), np.atleast_2d(np.asarray(q, float))
        n = max(len(p), len(q))
        ends = np.empty((n, 2, 2))
        ends[:, 0], ends[:, 1] = p, q
        xmin, xmax, ymin, ymax = self.bounds
        x, y = ends[..., 0], ends[..., 1]  # the bounds are convex: the nearest point to a wall is an end
        wall = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y])  # < 0 outside the bounds
        d = np.maximum(wall.min(axis=1), 0.0)
        depth = np.maximum(-wall[:, 1], 0.0)  # how deep the end point is in a wall or an obstacle
        if self.obstacles:
            d = np.minimum(d, shapely.distance(self.solid, shapely.linestrings(ends)))
            end = shapely.points(ends[:, 1])
            inside = shapely.contains(self.solid, end)
            depth[inside] = np.maximum(depth[inside], shapely.distance(self.solid.boundary, end[inside]))
        return np.where(d > 0, d, -depth) - self.robot_radius

    def segment_free(self, p, q) -> bool:
        """Whether one straight segment lies wholly in free space.

        Args:
            p: start (x, y), metres.
            q: end (x, y), metres.

        Returns:
            True iff the segment p-q is free.
        """
        return bool(self.segments_free(p, q)[0])

    def sample_free(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Points drawn uniformly from the free space (rejection sampling), the RRT's samples.

        Args:
            rng: numpy Generator.
            n: number of points.

        Returns:
            Array (n, 2), metres.
        """
        xmin, xmax, ymin, ymax = self.free_bounds
        lo, hi = np.array([xmin, ymin]), np.array([xmax, ymax])
        out = np.empty((0, 2))
        while len(out) < n:
            cand = lo + rng.random((2 * n, 2)) * (hi - lo)
            out = np.vstack([out, cand[self.points_free(cand)]])
        return out[:n]

    def inflated_by(self, margin: float, why: str) -> "Environment":
        """The same environment with the obstacles inflated by ``margin`` more.

        Args:
            margin: added to robot_radius (m), >= 0.
            why: names the margin in messages (e.g. "the CoM sway of the gaits").
        Returns:
            Environment.
        Raises:
            ConfigError: the inflated obstacles cover the start or the goal.
        """
        try:
            return dataclasses.replace(self, robot_radius=self.robot_radius + margin)
        except ConfigError as exc:
            raise ConfigError(f"{self.name}: with the obstacles inflated by robot_radius + {why} "
                              f"({self.robot_radius} + {margin:.3f} m): {exc}", exc.field, exc.value) from None

    def to_dict(self) -> dict:
        """The environment in the layout of an environment file (see the module docstring).

        Returns:
            Dict with name, bounds, robot_radius, start, goal, obstacles; ``from_dict`` inverts it.
        """
        return {
            "name": self.name,
            "bounds": list(self.bounds),
            "robot_radius": self.robot_radius,
            "start": {"x": self.start[0], "y": self.start[1], "heading_deg": self.heading_deg},
            "goal": {"x": self.goal[0], "y": self.goal[1], "tolerance": self.tolerance},
            "obstacles": [o.to_dict() for o in self.obstacles],
        }

    @classmethod
    def from_dict(cls, data: dict, trial_seed: int | None = None) -> "Environment":
        """Build and validate an environment from a parsed environment file.

        Args:
            data: the file's tables (layout of the module docstring).
            trial_seed: how the movers' ranges and wandering are drawn (``planning.motion``).

        Returns:
            The Environment.

        Raises:
            ConfigError: an unknown or missing key, a wrong type, or an inconsistency; the message
                names the field.
        """
        if not isinstance(data, dict):
            raise ConfigError(f"environment: expected a table, got {type(data).__name__}", "environment")
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise ConfigError(f"obstacles: expected an array of tables, got {obstacles!r}",
                              "obstacles", obstacles)
        f = load_dataclass(_File, {k: v for k, v in data.items() if k != "obstacles"})
        return cls(
            name=f.name,
            bounds=tuple(float(b) for b in f.bounds),
            robot_radius=float(f.robot_radius),
            start=(float(f.start.x), float(f.start.y)),
            heading_deg=_reduced_deg(float(f.start.heading_deg)),
            goal=(float(f.goal.x), float(f.goal.y)),
            tolerance=float(f.goal.tolerance),
            obstacles=tuple(_obstacle(o, f"obstacles[{i}]", i, f.bounds, trial_seed) for i, o in enumerate(obstacles)),
        )


def load_environment(path: str | Path, trial_seed: int | None = None) -> Environment:
    """Read and validate an environment TOML file.

    Args:
        path: the TOML file.
        trial_seed: how its movers' ranges and wandering are drawn (``planning.motion``).

    Returns:
        The Environment.

    Raises:
        ConfigError: a missing file, a TOML syntax error or an invalid environment; the message
            names the file and the field.
    """
    data = read_toml(path)
    try:
        return Environment.from_dict(data, trial_seed)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}", exc.field, exc.value) from None
