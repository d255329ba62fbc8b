"""pmcdt: planar maps through conforming Delaunay triangulations.

The layers point one way: the compiled core (``pmcdt._core``) knows nothing of
maps; ``pmcdt.geometry`` is the validated numpy API over it; the planar map,
the codec and the pipeline build on those.
"""

from .client import Client
from .conforming import (
    Conforming,
    conforming_delaunay,
    node_segments,
    validate_segments,
    verify_conforming,
)
from .constrained import constrained_delaunay, constrained_delaunay_edges
from .geometry import GRID_LIMIT, canonicalize, delaunay, delaunay_edges, triangle_edges
from .pipeline import DecodedMap, decode, encode
from .planarmap import PlanarMap, read

__all__ = ["GRID_LIMIT", "Client", "Conforming", "DecodedMap", "PlanarMap", "canonicalize",
           "conforming_delaunay", "constrained_delaunay", "constrained_delaunay_edges", "decode",
           "delaunay", "delaunay_edges", "encode", "node_segments", "read", "triangle_edges",
           "validate_segments", "verify_conforming"]
__version__ = "0.1.0"
