"""The .pmcdt stream: container, profiles and decoder (docs/format.md).

The codec knows triangulated maps and bytes; it knows nothing of GIS files or HTTP.
"""

from .container import MEDIA_TYPE, StreamError, section_sizes
from .decoded import DecodedMap
from .grid import Grid
from .stream import PROFILES, TriangulatedMap, decode, encode, read_header

__all__ = ["MEDIA_TYPE", "PROFILES", "DecodedMap", "Grid", "StreamError", "TriangulatedMap",
           "decode", "encode", "read_header", "section_sizes"]
