"""CertificateConfig: every number of the switched-system certificate a user may change."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError
from ..schema import SEED_MAX, Section, bounded


@dataclass(frozen=True)
class CertificateConfig(Section):
    """Settings of ``certify`` (paper Section III and IV-C; defaults are the paper's where it has one).

    The ``[certificate]`` table of the run configuration. z = (q1', theta') is in rad/s and V_p in
    (rad/s)^2.

    Args:
        kappa: level of N_p(kappa) = {V_p <= kappa}, (rad/s)^2 (paper: 0.0002).
        epsilon: decrease rate of (12), in (0, 1); None chooses
            eps_lin + epsilon_margin (1 - eps_lin) with eps_lin the largest linear rate
            max_z V_p(J_p z)/V_p(z) over the primitives (it is at least the squared spectral
            radius and equals it only for normal J_p).
        epsilon_margin: in (0, 1), used only when epsilon is None.
        poly_degree: degree of the polynomial model of rho_p in the SOS program (1..6).
        fit_radius: radius (rad/s, units of z) of the disk around z*_p where rho_p is sampled and
            modelled; the certified level never exceeds the largest sub-level set inside that disk.
        n_fit_samples: samples of the true map for the polynomial fit.
        n_check_samples: samples of the true map per re-check round.
        check_rounds: re-check rounds before rejecting.
        check_shrink: factor in (0, 1) applied to the smallest V of the violating samples when the
            level shrinks.
        bisection_iters: SOS feasibility problems per search phase (descent, then bisection).
        n_set_samples: dense samples used for mu(kappa) of Theorem 1.
        R: half-width of the box B_R of (19), rad/s (paper: 0.05); the larger required one is used
            if needed.
        seed: seed of every random sample.
    """

    kappa: float = bounded(0.0002, 0.0, 1.0, lo_open=True)
    epsilon: float | None = bounded(None, 0.0, 1.0, lo_open=True, hi_open=True)
    epsilon_margin: float = bounded(0.1, 0.0, 1.0, lo_open=True, hi_open=True)
    poly_degree: int = bounded(3, 1, 6)
    fit_radius: float = bounded(0.1, 0.0, 1.0, lo_open=True)
    n_fit_samples: int = bounded(2000, 50, 1_000_000)
    n_check_samples: int = bounded(4000, 100, 1_000_000)
    check_rounds: int = bounded(20, 1, 1000)
    check_shrink: float = bounded(0.9, 0.0, 1.0, lo_open=True, hi_open=True)
    bisection_iters: int = bounded(10, 1, 100)
    n_set_samples: int = bounded(20000, 100, 10_000_000)
    R: float = bounded(0.05, 0.0, 1.0, lo_open=True)
    seed: int = bounded(0, 0, SEED_MAX)

    def check(self, prefix: str = ""):
        """Enough fit samples for the polynomial model's coefficients.

        Args:
            prefix: prepended to field names in error messages (e.g. "certificate.").
        Raises:
            ConfigError: naming the field and its value.
        """
        n_coef = (self.poly_degree + 1) * (self.poly_degree + 2) // 2
        if not self.n_fit_samples >= max(50, 4 * n_coef):
            raise ConfigError(f"{prefix}n_fit_samples: must be at least {max(50, 4 * n_coef)}, got "
                              f"{self.n_fit_samples!r}", prefix + "n_fit_samples", self.n_fit_samples)
