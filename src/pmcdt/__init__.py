"""pmcdt: planar maps through conforming Delaunay triangulations.

The layers point one way: the compiled core (``pmcdt._core``) knows nothing of
maps; ``pmcdt.geometry`` is the validated numpy API over it.
"""

from .constrained import constrained_delaunay, constrained_delaunay_edges
from .geometry import GRID_LIMIT, canonicalize, delaunay, delaunay_edges, triangle_edges

__all__ = ["GRID_LIMIT", "canonicalize", "constrained_delaunay", "constrained_delaunay_edges",
           "delaunay", "delaunay_edges", "triangle_edges"]
__version__ = "0.1.0"
