"""pmcdt: planar maps through conforming Delaunay triangulations.

The layers point one way: the compiled core (``pmcdt._core``) knows nothing of
maps; ``pmcdt.geometry`` is the validated numpy API over it.
"""

from .client import Client
from .conforming import Conforming, conforming_delaunay, node_segments, validate_segments
from .geometry import GRID_LIMIT, canonicalize, delaunay, delaunay_edges, triangle_edges
from .planarmap import PlanarMap, read

__all__ = ["GRID_LIMIT", "Client", "Conforming", "PlanarMap", "canonicalize", "conforming_delaunay",
           "delaunay", "delaunay_edges", "node_segments", "read", "triangle_edges",
           "validate_segments"]
__version__ = "0.1.0"
