"""driftless: almost-driftless navigation of 3D limit-cycle walking bipeds.

Implements Veer, Motahar & Poulakakis, "Almost Driftless Navigation of 3D Limit-Cycle Walking
Bipeds" end to end: a 9-DoF 3D biped (model), its HZD controller and stride maps (control),
gait primitives (gaits), the switched-system certificate of Theorem 1 (stability), walking-arc
actions NWA/WAF/AWAF (16)-(18) (arcs), the drift study of Table I (experiments) and an RRT
planner among obstacles (planning).
"""

__version__ = "0.1.0"

from .errors import DriftlessError, ConfigError  # noqa: E402

__all__ = ["__version__", "DriftlessError", "ConfigError"]
