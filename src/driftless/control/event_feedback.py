"""Event-based stride feedback: at each stride's start (an impact), the gait's interior Bezier
coefficients are shifted by delta = -K (z - z*_p), a discrete law designed by LQR on the
linearised stride map (the event-based HZD control of Grizzle and co-workers, on the Poincare map).

The law acts on "bumps": for output j (q3..q9), the coefficients alpha[j, 2 .. M-2] move together.
The coefficients 0, 1, M-1 and M stay, so h_d and its slope at theta+ and theta- do not change:
the postures and velocities on S cap Z, the impact map, h_c's matching and every primitive's
fixed point z*_p are those of the open-loop library (delta = 0 at z*_p), and the AWAF actions,
fitted on the open-loop map, stay valid on the nominal orbit. Off by default (``[execute]
event_feedback``): the paper's reproduction runs the open-loop primitives.

Linearisation at z*_p (rad/s, and rad for delta): z_{k+1} - z* = A (z_k - z*) + B delta_k, with
A = d rho_p / dz and B[:, j] = d rho_p / d(bump j) by central differences at z*_p; K minimises
sum (z - z*)^T Q (z - z*) + delta^T R delta with Q = I and R = r I (``scipy.linalg.solve_discrete_are``).
The applied delta is clipped to +- max_delta per bump (a law that moves the gait far from the
library's would leave the region its constraints were checked in).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import solve_discrete_are

from ..errors import ConfigError
from ..model.robot import BipedModel
from ..schema import Section, bounded
from .gait import GaitParams
from .stride_map import StrideMap

FD_STEP = 1e-5  # rad, central-difference step of B


@dataclass(frozen=True)
class FeedbackConfig(Section):
    """``[feedback]``: ``event_feedback`` turns the event-based stride law on (off by default, so
    that walks run the library's primitives as the paper does); LQR with R = ``feedback_r`` I
    against Q = I; each bump clipped to ``feedback_max_rad`` (rad)."""

    event_feedback: bool = False
    feedback_r: float = bounded(0.1, 0.0, 1e6, lo_open=True)
    feedback_max_rad: float = bounded(0.1, 0.0, 1.0, lo_open=True)


def bump_directions(degree: int) -> np.ndarray:
    """The feedback's directions in coefficient space: one per output.

    Args:
        degree: the Bezier degree M of h_d (>= 4, so that coefficients 2 .. M-2 exist).
    Returns:
        (7, 7, M+1) array; direction j is 1 on alpha[j, 2 .. M-2] and 0 elsewhere.
    Raises:
        ConfigError: a degree below 4.
    """
    if degree < 4:
        raise ConfigError(f"event feedback needs Bezier degree >= 4 (interior coefficients 2..M-2), got {degree}",
                          "degree", degree)
    D = np.zeros((7, 7, degree + 1))
    for j in range(7):
        D[j, j, 2:degree - 1] = 1.0
    return D


@dataclass(frozen=True)
class PrimitiveFeedback:
    """The law of one primitive: its fixed point z*_p (rad/s), the gain K (7 x 2, rad per rad/s),
    the linearisation (A, B) it was designed on and the closed loop's spectral radius at z*_p."""

    name: str
    z_star: np.ndarray
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray

    @property
    def open_radius(self) -> float:
        """Spectral radius of A (the open-loop stride map at z*_p)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A))))

    @property
    def closed_radius(self) -> float:
        """Spectral radius of A - B K (the linearised closed stride map)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A - self.B @ self.K))))


@dataclass(frozen=True)
class EventFeedback:
    """delta = clip(-K_p (z - z*_p), +-max_delta) on the bumps of ``bump_directions``, per primitive
    (looked up by the gait's name)."""

    laws: tuple[PrimitiveFeedback, ...]
    max_delta: float = 0.1

    def law(self, name: str) -> PrimitiveFeedback:
        """The law of the primitive called ``name``.

        Raises:
            ConfigError: no law for that primitive.
        """
        for law in self.laws:
            if law.name == name:
                return law
        raise ConfigError(f"event feedback: no law for primitive {name!r} (have {[l.name for l in self.laws]})",
                          "primitive", name)

    def correction(self, name: str, z) -> np.ndarray:
        """delta (rad, one per output) for the pre-impact z (rad/s) that starts a stride of ``name``.
        Exactly zero at z = z*_p."""
        law = self.law(name)
        d = -law.K @ (np.asarray(z, float) - law.z_star)
        return np.clip(d, -self.max_delta, self.max_delta)

    def adjust(self, gait: GaitParams, z) -> GaitParams:
        """The gait the stride from z runs: ``gait`` with its bumps shifted by ``correction``.

        Args:
            gait: the primitive's open-loop gait.
            z: the measured pre-impact state (q1', theta') (rad/s).
        Returns:
            GaitParams (``gait`` itself when the correction is zero).
        """
        d = self.correction(gait.name, z)
        if not np.any(d):
            return gait
        return replace(gait, alpha=shifted_alpha(gait.alpha, d))


def shifted_alpha(alpha: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """alpha + sum_j delta_j D_j (``bump_directions``).

    Args:
        alpha: (7, M+1) coefficients.
        delta: 7 bump amplitudes (rad).
    Returns:
        The shifted (7, M+1) coefficients.
    """
    return alpha + np.einsum("j,jkm->km", np.asarray(delta, float), bump_directions(alpha.shape[1] - 1))


def design_event_feedback(model: BipedModel, gaits: list[GaitParams], fixed_points, r_weight: float = 0.1,
                          max_delta: float = 0.1, steps_per_step: int = 40, method: str = "rk4") -> EventFeedback:
    """LQR on each primitive's linearised stride map.

    Args:
        model: the controller's model of the robot.
        gaits: the primitives' open-loop gaits (names are the laws' keys).
        fixed_points: their fixed points z*_p (rad/s).
        r_weight: r of R = r I (the cost of 1 rad of bump against 1 rad/s of z error), > 0.
        max_delta: the clip of each bump (rad), > 0.
        steps_per_step, method: the reduced map's grid and integrator used for the linearisation.
    Returns:
        EventFeedback.
    Raises:
        ConfigError: a bad weight or clip.
    """
    for name, v in (("r_weight", r_weight), ("max_delta", max_delta)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise ConfigError(f"{name}: expected a positive number, got {v!r}", name, v)
    laws = []
    for g, z in zip(gaits, fixed_points):
        z = np.asarray(z, float)
        sm = StrideMap(model, g, steps_per_step, method=method)
        A = sm.jacobian(z)
        D = bump_directions(g.degree)
        B = np.zeros((2, 7))
        for j in range(7):
            up, dn = (StrideMap(model, replace(g, alpha=g.alpha + s * FD_STEP * D[j]), steps_per_step,
                                surface=sm.surface, method=method).rho(z) for s in (1.0, -1.0))
            B[:, j] = (up - dn) / (2 * FD_STEP)
        R = r_weight * np.eye(7)
        P = solve_discrete_are(A, B, np.eye(2), R)
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        laws.append(PrimitiveFeedback(g.name, z, K, A, B))
    return EventFeedback(tuple(laws), float(max_delta))
