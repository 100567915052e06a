"""The box B_R(z_bar) = {z : |z - z_bar|_inf <= R} of (19), on which the AWAF fits (18) are valid.

States are scaled to u = (z - z_bar)/R, so the box is [-1, 1]^2. A state counts as inside when
|u|_inf <= 1 + TOL (TOL absorbs the rounding of mesh nodes placed on the boundary).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, DomainError

TOL = 1e-9


@dataclass(frozen=True)
class Box:
    """B_R(z_bar) of (19): ``center`` = z_bar (2 values), ``radius`` = R > 0."""

    center: tuple[float, float]
    radius: float

    def __post_init__(self):
        c = tuple(float(x) for x in self.center)
        if len(c) != 2 or not all(math.isfinite(x) for x in c):
            raise ConfigError(f"center: expected 2 finite numbers, got {self.center!r}", "center",
                              self.center)
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ConfigError(f"radius: must be a positive number, got {self.radius!r}", "radius",
                              self.radius)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))

    def scale(self, Z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Scaled coordinates (u1, u2) of the states Z ((n, 2) or (2,)) and the inside mask."""
        Z = np.asarray(Z, dtype=float).reshape(-1, 2)
        u1 = (Z[:, 0] - self.center[0]) / self.radius
        u2 = (Z[:, 1] - self.center[1]) / self.radius
        inside = np.maximum(np.abs(u1), np.abs(u2)) <= 1.0 + TOL
        return u1, u2, inside

    def contains(self, Z) -> np.ndarray:
        """Membership of states in B_R (19).

        Args:
            Z: (n, 2) or (2,) states (rad/s).
        Returns:
            (n,) bool.
        """
        return self.scale(Z)[2]

    def domain_error(self, Z, inside: np.ndarray | None = None) -> DomainError:
        """The DomainError for the first state of Z outside the box (Z must have one)."""
        Z = np.asarray(Z, dtype=float).reshape(-1, 2)
        inside = self.contains(Z) if inside is None else inside
        bad = np.flatnonzero(~inside)
        z = Z[bad[0]]
        dist = np.max(np.abs(z - np.array(self.center)))
        more = f" (and {bad.size - 1} more of {len(Z)} states)" if bad.size > 1 else ""
        return DomainError(
            f"state z = ({z[0]:.6g}, {z[1]:.6g}) lies outside the AWAF box B_R(z_bar) = "
            f"{{z : |z - ({self.center[0]:.6g}, {self.center[1]:.6g})|_inf <= {self.radius:.6g}}} "
            f"(|z - z_bar|_inf = {dist:.6g}){more}")
