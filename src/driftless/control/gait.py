"""Gait parameters: the virtual constraints of one step and the turning amplitude.

See docs/architecture.md §3.

A gait primitive is a base gait (Bezier coefficients ``alpha`` of h_d for q3..q9, the pre-impact
stance-leg angle ``theta_minus``, the correction fraction of h_c) plus the turning amplitude
``beta`` of h_s. theta+ is not a free parameter: it is theta of the relabeled pre-impact posture.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .bezier import bezier, elevate


@dataclass(frozen=True)
class GaitParams:
    alpha: np.ndarray  # (7, M+1) Bezier coefficients, rows q3..q9
    theta_minus: float
    beta: float = 0.0
    hs_index: int = 4  # output (0-based in q3..q9) that h_s acts on: 4 = q7, swing hip roll
    corr_frac: float = 0.5  # h_c vanishes (with its slope) at this fraction of the step
    name: str = "gait"
    hs_aux: float = 0.0  # h_s also acts on output hs_aux_index with beta * hs_aux: the turning
    hs_aux_index: int = 2  # direction is e_{hs_index} + hs_aux e_{hs_aux_index} (2 = q5, stance hip pitch)

    def __post_init__(self):
        a = np.asarray(self.alpha, float)
        if a.ndim != 2 or a.shape[0] != 7 or a.shape[1] < 3:
            raise ConfigError(f"alpha: expected a 7 x (M+1) array with M >= 2, got shape {a.shape}",
                              "alpha", a.shape)
        if not np.all(np.isfinite(a)):
            raise ConfigError("alpha: coefficients must be finite", "alpha")
        object.__setattr__(self, "alpha", a)
        if not 0.05 <= self.corr_frac <= 0.95:
            raise ConfigError(f"corr_frac: must lie in [0.05, 0.95], got {self.corr_frac!r}",
                              "corr_frac", self.corr_frac)
        for name in ("hs_index", "hs_aux_index"):
            if not 0 <= getattr(self, name) < 7:
                raise ConfigError(f"{name}: must be 0..6, got {getattr(self, name)!r}", name, getattr(self, name))
        if self.hs_aux_index == self.hs_index or not np.isfinite(self.hs_aux):
            raise ConfigError(f"hs_aux: needs a finite ratio on another output than hs_index, got "
                              f"{self.hs_aux!r} on {self.hs_aux_index}", "hs_aux", self.hs_aux)

    @property
    def degree(self) -> int:
        return self.alpha.shape[1] - 1

    def with_beta(self, beta: float, name: str | None = None) -> "GaitParams":
        return replace(self, beta=float(beta), name=name or self.name)

    def hs_vector(self) -> np.ndarray:
        """The h_s amplitudes on q3..q9 (rad): beta (e_{hs_index} + hs_aux e_{hs_aux_index})."""
        v = np.zeros(7)
        v[self.hs_index] = self.beta
        v[self.hs_aux_index] += self.beta * self.hs_aux
        return v

    def to_dict(self) -> dict:
        return {"name": self.name, "alpha": self.alpha.tolist(), "theta_minus": self.theta_minus,
                "beta": self.beta, "hs_index": self.hs_index, "corr_frac": self.corr_frac, "hs_aux": self.hs_aux,
                "hs_aux_index": self.hs_aux_index}

    @classmethod
    def from_dict(cls, d: dict) -> "GaitParams":
        try:
            return cls(alpha=np.array(d["alpha"], float), theta_minus=float(d["theta_minus"]),
                       beta=float(d.get("beta", 0.0)), hs_index=int(d.get("hs_index", 4)),
                       corr_frac=float(d.get("corr_frac", 0.5)), name=str(d.get("name", "gait")),
                       hs_aux=float(d.get("hs_aux", 0.0)), hs_aux_index=int(d.get("hs_aux_index", 2)))
        except KeyError as exc:
            raise ConfigError(f"gait parameters: missing key {exc.args[0]!r}", exc.args[0]) from None

    def save(self, path: str | Path):
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path: str | Path) -> "GaitParams":
        try:
            return cls.from_dict(json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read gait parameters: {exc}", str(path)) from None


def path_terms(theta, alpha, th_p, th_m, th_c, y0, dy0, hs, hc_on):
    """q_a(theta) = h_d + h_c + h_s and its first two theta-derivatives (paper (5)-(6)).

    See docs/architecture.md §3.

    h_d: Bezier in s = (theta - theta+)/(theta- - theta+).
    h_c: cubic Hermite in tau = (theta - theta+)/(theta_c - theta+) on [theta+, theta_c] matching
         (y0, dy0) at theta+ and vanishing with its slope at theta_c; ``hc_on`` (0/1) selects the
         segment, so the integrator never steps across the kink at theta_c.
    h_s: hs * 16 s^2 (1-s)^2, which vanishes with its slope at both ends of the step, so every
         step ends on S cap Z whatever the primitive (see the README: 4 s (1-s) does not).
    Works on numpy arrays or CasADi symbols (generic arithmetic).
    """

    ds = 1.0 / (th_m - th_p)
    s = (theta - th_p) * ds
    hd = bezier(alpha, s, 0)
    hd1 = bezier(alpha, s, 1) * ds
    hd2 = bezier(alpha, s, 2) * ds * ds
    b = 16 * s**2 * (1 - s) ** 2
    b1 = 32 * s * (1 - s) * (1 - 2 * s) * ds
    b2 = 32 * (1 - 6 * s + 6 * s**2) * ds * ds
    dc = th_c - th_p
    t = (theta - th_p) / dc
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h00d, h10d = (6 * t**2 - 6 * t) / dc, (3 * t**2 - 4 * t + 1)
    h00dd, h10dd = (12 * t - 6) / dc**2, (6 * t - 4) / dc
    hc = y0 * h00 + dy0 * dc * h10
    hc1 = y0 * h00d + dy0 * h10d
    hc2 = y0 * h00dd + dy0 * h10dd
    return (hd + hs * b + hc_on * hc, hd1 + hs * b1 + hc_on * hc1, hd2 + hs * b2 + hc_on * hc2)


def turn_coefficients(hs: np.ndarray, degree: int) -> np.ndarray:
    """h_s = hs 16 s^2 (1 - s)^2 of ``path_terms`` as Bezier coefficients of degree ``degree``.

    16 s^2 (1 - s)^2 = (16 / 6) B_{2,4}(s), elevated to the degree: h_d + h_s is then one Bezier
    polynomial (exactly), which ``hzd.StepOutputs.retargeted`` cuts where a step is re-targeted.

    Args:
        hs: (7,) amplitudes (rad); degree: M >= 4.
    Returns:
        (7, M+1) coefficients.
    Raises:
        ValueError: a degree below 4 (h_s is of degree 4).
    """
    if degree < 4:
        raise ValueError(f"h_s is a polynomial of degree 4; Bezier degree {degree} cannot hold it")
    c = np.zeros((7, 5))
    c[:, 2] = np.asarray(hs, float) * 16.0 / 6.0
    while c.shape[1] - 1 < degree:
        c = elevate(c)
    return c


def configuration(theta, qa, dqa=None, ddqa=None, q1=0.0):
    """Psi(q1, theta): the configuration on the zero-dynamics surface, with d/dtheta terms.

    q2 = -theta - q4/2 (theta = -q2 - q4/2); returns (q, dq/dtheta, d2q/dtheta2) for numpy input.
    """
    q = np.concatenate([[q1, -theta - qa[1] / 2], qa])
    if dqa is None:
        return q
    dq = np.concatenate([[0.0, -1.0 - dqa[1] / 2], dqa])
    ddq = np.concatenate([[0.0, -ddqa[1] / 2], ddqa])
    return q, dq, ddq
