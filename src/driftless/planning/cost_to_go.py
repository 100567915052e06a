"""The walking distance to the goal: a geodesic distance field over the standing obstacles' free
space, the receding-horizon planner's cost-to-go (docs/architecture.md §10).

The free space of ``env`` (the standing obstacles inflated by its robot radius, the walls) is
gridded at ``resolution_m``; the distance from every free cell to the goal's cell is found by
Dijkstra on the 8-connected grid (scipy's ``csgraph``). A point's cost is its cell's distance; a
point off the free grid costs ``np.inf``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..errors import ConfigError
from .environment import Environment

MAX_CELLS = 4_000_000


@dataclass(frozen=True)
class CostToGo:
    """distance[i, j]: the walking distance (m) from cell (i, j) (x = x0 + i res, y = y0 + j res)
    to the goal; inf where the cell is not free or cannot reach it."""

    distance: np.ndarray
    x0: float
    y0: float
    resolution: float

    def __call__(self, xy) -> np.ndarray:
        """The cost-to-go of points (n, 2) (m)."""
        xy = np.atleast_2d(np.asarray(xy, float))
        i = np.rint((xy[:, 0] - self.x0) / self.resolution).astype(int)
        j = np.rint((xy[:, 1] - self.y0) / self.resolution).astype(int)
        ok = (i >= 0) & (i < self.distance.shape[0]) & (j >= 0) & (j < self.distance.shape[1])
        out = np.full(len(xy), np.inf)
        out[ok] = self.distance[i[ok], j[ok]]
        return out


def cost_to_go(env: Environment, resolution_m: float) -> CostToGo:
    """The geodesic distance field to ``env``'s goal (module docstring).

    Args:
        env: the scene (its standing obstacles and walls, inflated by its robot radius).
        resolution_m: the grid's spacing (m).
    Returns:
        CostToGo.
    Raises:
        ConfigError: a grid too fine for the memory, or a goal off the free grid.
    """
    xmin, xmax, ymin, ymax = env.free_bounds
    nx, ny = int(np.floor((xmax - xmin) / resolution_m)) + 1, int(np.floor((ymax - ymin) / resolution_m)) + 1
    if nx * ny > MAX_CELLS:
        raise ConfigError(f"cost to go: a grid of {nx} x {ny} cells at {resolution_m} m is too fine (at most "
                          f"{MAX_CELLS}); make [horizon] grid_m coarser", "grid_m", resolution_m)
    xs, ys = xmin + resolution_m * np.arange(nx), ymin + resolution_m * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    free = ~shapely.intersects_xy(env.blocked, X.ravel(), Y.ravel()).reshape(nx, ny)
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, w = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = free[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)]
        b = free[max(0, di):nx - max(0, -di) if di < 0 else nx, max(0, dj):ny + min(0, dj) if dj < 0 else ny]
        a_idx = idx[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)]
        b_idx = idx[max(0, di):nx - max(0, -di) if di < 0 else nx, max(0, dj):ny + min(0, dj) if dj < 0 else ny]
        both = a & b
        rows.append(a_idx[both])
        cols.append(b_idx[both])
        w.append(np.full(int(both.sum()), resolution_m * np.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    graph = coo_matrix((np.concatenate([ww, ww]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                       shape=(nx * ny, nx * ny)).tocsr()
    gi = int(np.rint((env.goal[0] - xmin) / resolution_m))
    gj = int(np.rint((env.goal[1] - ymin) / resolution_m))
    if not (0 <= gi < nx and 0 <= gj < ny and free[gi, gj]):
        raise ConfigError(f"cost to go: the goal {env.goal} is off the free grid", "goal", env.goal)
    dist = dijkstra(graph, indices=int(idx[gi, gj]))
    return CostToGo(dist.reshape(nx, ny), float(xmin), float(ymin), float(resolution_m))
