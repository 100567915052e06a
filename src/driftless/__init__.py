"""driftless: almost-driftless navigation of 3D limit-cycle walking bipeds.

Implements Veer, Motahar & Poulakakis, "Almost Driftless Navigation of 3D Limit-Cycle Walking
Bipeds" end to end: a 9-DoF 3D biped (model), its HZD controller and stride maps (control),
gait primitives (gaits), the switched-system certificate of Theorem 1 (stability), walking-arc
actions NWA/WAF/AWAF (16)-(18) (arcs), the drift study of Table I (experiments) and an RRT
planner among obstacles (planning).
"""

__version__ = "0.1.0"

import os as _os

# BLAS runs single-threaded: every matrix here is small, and the thread count changes rounding (an
# SLSQP step, a least-squares fit), so results would depend on the core count and on whether a
# Dask cluster (whose workers, and whose parent, run BLAS on one thread) is running.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ[_var] = "1"
import numpy as _np  # noqa: E402,F401  (loaded now so that the limit below reaches its BLAS)
from threadpoolctl import threadpool_limits as _threadpool_limits  # noqa: E402

_threadpool_limits(limits=1, user_api="blas")

from .errors import DriftlessError, ConfigError  # noqa: E402

__all__ = ["__version__", "DriftlessError", "ConfigError"]
