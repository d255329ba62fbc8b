"""pmcdt: planar maps through conforming Delaunay triangulations.

The layers point one way: the compiled core (``pmcdt._core``) knows nothing of
maps; ``pmcdt.geometry`` is the validated numpy API over it.
"""

from .geometry import GRID_LIMIT, canonicalize, delaunay, delaunay_edges, triangle_edges
from .planarmap import PlanarMap, read

__all__ = ["GRID_LIMIT", "PlanarMap", "canonicalize", "delaunay", "delaunay_edges", "read",
           "triangle_edges"]
__version__ = "0.1.0"
