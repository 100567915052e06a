"""CertificateConfig: every number of the switched-system certificate a user may change."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..config import load_dataclass
from ..errors import ConfigError


@dataclass(frozen=True)
class CertificateConfig:
    """Settings of ``certify`` (paper Section III and IV-C; defaults are the paper's where it has one).

    kappa: level of N_p(kappa) = {V_p <= kappa} (paper: 0.0002).
    epsilon: decrease rate of (12), in (0, 1); None chooses eps_lin + epsilon_margin (1 - eps_lin)
        with eps_lin the largest linear rate max_z V_p(J_p z)/V_p(z) over the primitives (it is at
        least the squared spectral radius and equals it only for normal J_p).
    epsilon_margin: in (0, 1), used only when epsilon is None.
    poly_degree: degree of the polynomial model of rho_p in the SOS program (1..6).
    fit_radius: radius (units of z) of the disk around z*_p where rho_p is sampled and modelled;
        the certified level never exceeds the largest sub-level set inside that disk.
    n_fit_samples, n_check_samples: samples of the true map for the fit and per re-check round.
    check_rounds, check_shrink: re-check rounds before rejecting, and the factor applied to the
        smallest V of the violating samples when the level shrinks.
    bisection_iters: SOS feasibility problems per search phase (descent, then bisection).
    n_set_samples: dense samples used for mu(kappa).
    R: half-width of the box B_R of (19) (paper: 0.05); the larger required one is used if needed.
    seed: seed of every random sample.
    """

    kappa: float = 0.0002
    epsilon: float | None = None
    epsilon_margin: float = 0.25
    poly_degree: int = 3
    fit_radius: float = 0.1
    n_fit_samples: int = 2000
    n_check_samples: int = 4000
    check_rounds: int = 20
    check_shrink: float = 0.9
    bisection_iters: int = 10
    n_set_samples: int = 20000
    R: float = 0.05
    seed: int = 0

    def validate(self, prefix: str = ""):
        def bad(name: str, why: str):
            v = getattr(self, name)
            raise ConfigError(f"{prefix}{name}: {why}, got {v!r}", prefix + name, v)

        for name in ("poly_degree", "n_fit_samples", "n_check_samples", "check_rounds",
                     "bisection_iters", "n_set_samples", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                bad(name, "must be an integer")
        if not self.kappa > 0:
            bad("kappa", "must be positive")
        eps = self.epsilon
        if eps is not None and (isinstance(eps, bool) or not isinstance(eps, (int, float))
                                or not 0.0 < eps < 1.0):
            bad("epsilon", "must lie in (0, 1) (or be omitted to choose it automatically)")
        if not 0.0 < self.epsilon_margin < 1.0:
            bad("epsilon_margin", "must lie in (0, 1)")
        if not 1 <= self.poly_degree <= 6:
            bad("poly_degree", "must lie in 1..6")
        if not self.fit_radius > 0:
            bad("fit_radius", "must be positive")
        n_coef = (self.poly_degree + 1) * (self.poly_degree + 2) // 2
        if not self.n_fit_samples >= max(50, 4 * n_coef):
            bad("n_fit_samples", f"must be at least {max(50, 4 * n_coef)}")
        for name, least in (("n_check_samples", 100), ("n_set_samples", 100), ("check_rounds", 1),
                            ("bisection_iters", 1)):
            if not getattr(self, name) >= least:
                bad(name, f"must be at least {least}")
        if not 0.0 < self.check_shrink < 1.0:
            bad("check_shrink", "must lie in (0, 1)")
        if not self.R > 0:
            bad("R", "must be positive")
        if not self.seed >= 0:
            bad("seed", "must be >= 0")

    def to_dict(self) -> dict:
        """JSON-friendly dict; epsilon None (automatic) is omitted, so the dict also fits TOML."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    @classmethod
    def from_dict(cls, data: dict) -> "CertificateConfig":
        """Checked construction (unknown keys, wrong types, ranges); epsilon absent or None = auto."""
        data = dict(data)
        epsilon = data.pop("epsilon", None)
        cfg = load_dataclass(cls, data)
        if epsilon is None:
            return cfg
        if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)):
            raise ConfigError(f"epsilon: expected a number, got {epsilon!r}", "epsilon", epsilon)
        cfg = dataclasses.replace(cfg, epsilon=float(epsilon))
        cfg.validate()
        return cfg
