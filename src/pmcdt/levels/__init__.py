"""Multi-scale levels of a planar map: valid coarser maps on the same grid (docs/levels.md)."""

from .check import check_level, exact_faces, far_vertices, hausdorff_errors
from .hierarchy import Level, build_levels, default_tolerances

__all__ = ["Level", "build_levels", "check_level", "default_tolerances", "exact_faces",
           "far_vertices", "hausdorff_errors"]
