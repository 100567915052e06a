"""The HZD controller of the full-order model: outputs (5)-(6) and input-output linearisation.

y = q_a - h_d(theta) - h_c(theta) - h_s(theta), theta = -q2 - q4/2. With H = dy/dq,
    ydd = H M^-1 (B u - h) - h''(theta) theta'^2,
so u* = (H M^-1 B)^-1 (H M^-1 h + h'' theta'^2 - Kp y - Kd y'); with Kp = Kd = 0 this is the
paper's u*_p = -(Lg Lf h)^-1 Lf^2 h, and the PD terms only guard against integration drift.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model.chain import THETA_GRAD
from ..model.robot import B_MATRIX
from .gait import GaitParams, path_terms, turn_coefficients
from .surface import Surface
from .bezier import bezier_np, subdivide


def theta_of(q: np.ndarray) -> float:
    return float(-q[1] - q[3] / 2)


@dataclass
class StepOutputs:
    """The output function of one step: h_d, the turning term with sign, and h_c's coefficients."""

    gait: GaitParams
    theta_plus: float
    theta_minus: float
    sign: float  # +1 left step, -1 right step (mirrored coordinates)
    y0: np.ndarray
    dy0: np.ndarray

    @property
    def theta_c(self) -> float:
        return self.theta_plus + self.gait.corr_frac * (self.theta_minus - self.theta_plus)

    @classmethod
    def after_impact(cls, gait: GaitParams, surf: Surface, q: np.ndarray, qd: np.ndarray, sign: float):
        """h_c matched to the post-impact state (q, qd) so that y = y' = 0 at theta+."""
        return cls._matched(gait, surf.theta_plus, surf.theta_minus, q, qd, sign)

    @classmethod
    def on_path(cls, gait: GaitParams, theta_plus: float, theta_minus: float, q: np.ndarray, qd: np.ndarray,
                sign: float) -> "StepOutputs":
        """Outputs on ``gait``'s path over [theta_plus, theta_minus] with h_c matched to (q, qd) at
        its theta (a step that starts inside its range: the step back's re-step,
        ``walk.step_back``).

        Args:
            gait: the path (its alpha, h_s, corr_frac); theta_plus, theta_minus: its range (rad);
            q, qd: the state (theta' > 0); sign: the step's sign.
        Returns:
            StepOutputs.
        """
        return cls._matched(gait, theta_plus, theta_minus, q, qd, sign)

    @classmethod
    def _matched(cls, gait: GaitParams, theta_plus: float, theta_minus: float, q, qd, sign: float):
        th = theta_of(q)
        thd = float(THETA_GRAD @ qd)
        ds = 1.0 / (theta_minus - theta_plus)
        s = (th - theta_plus) * ds
        y0 = q[2:] - bezier_np(gait.alpha, s, 0)
        dy0 = qd[2:] / thd - bezier_np(gait.alpha, s, 1) * ds
        return cls(gait, theta_plus, theta_minus, sign, y0, dy0)

    def retargeted(self, q: np.ndarray, qd: np.ndarray, corr_frac: float, landing=None) -> "StepOutputs":
        """The rest of this step from the measured state (q, qd), re-targeted: the same h_d + h_s
        on [theta, theta-] (cut from this step's by de Casteljau, so the curve is the same to
        rounding), and a new h_c matched to (q, qd) that vanishes at ``corr_frac`` of the rest.
        After a push this brings the outputs back along a path from where the push left them,
        instead of the PD terms' chase of a jump. With a ``landing`` the rest of the path ends at
        its posture instead (foot placement, ``control.placement``): Bezier coefficients 2..M of
        the cut path move by the change of the end, so the path's start (value and slope) stays
        and its end slope too, and theta- becomes the landing's theta.

        Args:
            q, qd: the measured state (theta inside this step, theta' > 0).
            corr_frac: where the new h_c vanishes, as a fraction of [theta, theta-].
            landing: a ``placement.Landing`` (its theta past the present one), or None.
        Returns:
            StepOutputs (theta_plus = theta of q; its gait has beta 0, h_s folded into alpha).
        Raises:
            ValueError: a landing at or before the present theta.
        """
        g = self.gait
        th = theta_of(q)
        s = (th - self.theta_plus) / (self.theta_minus - self.theta_plus)
        cut = subdivide(g.alpha + turn_coefficients(self.sign * g.hs_vector(), g.degree), s)
        end = self.theta_minus
        if landing is not None:
            if not landing.theta > th:
                raise ValueError(f"a landing at theta = {landing.theta:.4f} rad is not ahead of theta = {th:.4f} rad")
            cut[:, 2:] += (np.asarray(landing.qa, float) - cut[:, -1])[:, None]
            end = landing.theta
        rest = replace(g, alpha=cut, beta=0.0, corr_frac=corr_frac, theta_minus=end)
        return self._matched(rest, th, end, q, qd, self.sign)

    def path_params(self) -> np.ndarray:
        """The parameter vector P of the compiled functions (``zero_dynamics._unpack_path``)."""
        return np.concatenate([self.gait.alpha.ravel(order="F"), [self.theta_plus, self.theta_minus,
                               self.theta_c], self.y0, self.dy0, self.sign * self.gait.hs_vector()])

    def path(self, theta: float):
        hc_on = 1.0 if theta < self.theta_c else 0.0
        return path_terms(theta, self.gait.alpha, self.theta_plus, self.theta_minus, self.theta_c,
                          self.y0, self.dy0, self.sign * self.gait.hs_vector(), hc_on)

    def output(self, q, qd):
        """(y, y') of (6)."""
        th = theta_of(q)
        h, h1, _ = self.path(th)
        thd = float(THETA_GRAD @ qd)
        return q[2:] - h, qd[2:] - h1 * thd


class IOLinearizingController:
    """u*(x) for one step's outputs, with optional PD terms on y."""

    def __init__(self, outputs: StepOutputs, kp: float = 0.0, kd: float = 0.0):
        self.out = outputs
        self.kp, self.kd = kp, kd

    def __call__(self, q, qd, M, h):
        th = theta_of(q)
        hv, h1, h2 = self.out.path(th)
        thd = float(THETA_GRAD @ qd)
        H = np.zeros((7, 9))
        H[:, 2:] = np.eye(7)
        H -= np.outer(h1, THETA_GRAD)
        y = q[2:] - hv
        yd = H @ qd
        Minv_B = np.linalg.solve(M, np.column_stack([B_MATRIX, h]))
        A = H @ Minv_B[:, :7]
        rhs = H @ Minv_B[:, 7] + h2 * thd**2 - self.kp * y - self.kd * yd
        return np.linalg.solve(A, rhs)
