"""Switched-system certificate of Theorem 1 (paper Sections III, IV-C; docs/architecture.md §5).

``certify(maps, fixed_points, jacobians, config)`` returns a ``Certificate`` with the Lyapunov
functions V_p, their SOS-certified and sample-checked levels, kappa, omega_p, mu, N_d (13), the sets
N, M_p, M-bar, M-underbar, D and the box B_R (19).
"""

from .certificate import Certificate, PrimitiveCertificate, certify
from .config import CertificateConfig
from .lyapunov import ellipse_boundary, linear_decrease_ratio, lyapunov_matrix, lyapunov_value

__all__ = ["Certificate", "CertificateConfig", "PrimitiveCertificate", "certify",
           "ellipse_boundary", "linear_decrease_ratio", "lyapunov_matrix", "lyapunov_value"]
