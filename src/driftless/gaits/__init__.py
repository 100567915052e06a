"""Gait primitives: the optimised library of R1 (straight), R2/R3 (turn left/right)
(docs/architecture.md §5)."""

from .library import GaitLibrary, build_library, load_library, shipped_library_path
from .optimize import GaitOptConfig, initial_guess, optimize_library, refine_library

__all__ = ["GaitLibrary", "GaitOptConfig", "build_library", "load_library", "optimize_library",
           "refine_library", "shipped_library_path", "initial_guess"]
