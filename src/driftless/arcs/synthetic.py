"""An analytic stand-in for the exact walking-arc map (17), for tests, benchmarks and examples.

It is not the robot: it has the shape of the real map (three primitives, straight and +-45 deg
turns, stable fixed points near z = (2.2, 0.78), strides of about 0.68 m) with closed forms, so
fits, drift studies and planners can be checked against known answers. With dz = z - z*_p:

    rho_p(z) = z*_p + A dz + (0.4 dz1^2 - 0.2 dz1 dz2, 0.3 dz2^2 + 0.1 dz1 dz2)   (quadratic)
    dq1_p(z) = h_p + 0.3 sin(4 dz1) + 0.1 dz2
    l_p(z)   = 0.68 exp(0.6 dz2) + 0.1 dz1
    s_p(z)   = h_p / 2 + 0.05 tanh(3 dz1)

where h_p is the nominal heading change. States farther than ``fall_radius`` (inf-norm) from the
centroid of the fixed points "fall" (ok=False).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arc import ArcBatch

_A = np.array([[0.15, 0.04], [-0.02, 0.08]])  # d rho / dz at the fixed point; eigenvalues 0.14, 0.09


@dataclass(frozen=True)
class AnalyticArcs:
    """Callable ``waf(p, Z) -> ArcBatch`` for p = 0, 1, 2 (picklable, so usable with workers)."""

    fixed_points: tuple[tuple[float, float], ...] = ((2.20, 0.78), (2.23, 0.79), (2.17, 0.77))
    headings: tuple[float, ...] = (0.0, math.pi / 4, -math.pi / 4)
    fall_radius: float = math.inf

    def __call__(self, p: int, Z) -> ArcBatch:
        Z = np.asarray(Z, dtype=float).reshape(-1, 2)
        zs = np.array(self.fixed_points[p])
        d = Z - zs
        d1, d2 = d[:, 0], d[:, 1]
        quad = np.column_stack([0.4 * d1 ** 2 - 0.2 * d1 * d2, 0.3 * d2 ** 2 + 0.1 * d1 * d2])
        h = self.headings[p]
        centroid = np.mean(self.fixed_points, axis=0)
        return ArcBatch(z_next=zs + d @ _A.T + quad,
                        dq1=h + 0.3 * np.sin(4 * d1) + 0.1 * d2,
                        l=0.68 * np.exp(0.6 * d2) + 0.1 * d1,
                        s=h / 2 + 0.05 * np.tanh(3 * d1),
                        ok=np.max(np.abs(Z - centroid), axis=1) <= self.fall_radius)
