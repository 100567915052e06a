"""Walking-arc actions (Section IV): NWA (16), WAF (17), AWAF (18) fitted on the box B_R (19)."""

from .actions import AWAF, FUNCTIONS, NWA, WAF
from .box import Box
from .fit import AwafBuild, FitConfig, build_awaf, fit_awaf
from .mesh import Mesh, MeshValues, evaluate_mesh, sample_mesh
from .polyfit import PolyFit, fit_poly

__all__ = ["AWAF", "FUNCTIONS", "NWA", "WAF", "Box", "FitConfig",
           "AwafBuild", "build_awaf", "fit_awaf", "Mesh", "MeshValues", "evaluate_mesh", "sample_mesh", "PolyFit",
           "fit_poly"]
