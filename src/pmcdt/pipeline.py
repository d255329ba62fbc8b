"""The whole pipeline, in order: read -> planar map -> conforming triangulation -> stream."""

from __future__ import annotations

from typing import Any

from .codec import DecodedMap, decode
from .codec import encode as encode_stream
from .embed import embed


def planar_map_of(source: Any, **read_options: Any):
    """A PlanarMap from a PlanarMap, a path or a GeoDataFrame (read options as `pmcdt.read`)."""
    from .planarmap import PlanarMap

    if isinstance(source, PlanarMap):
        if read_options:
            raise ValueError(f"read options {sorted(read_options)} given with a PlanarMap")
        return source
    from .planarmap import read

    return read(source, **read_options)


def triangulate(planar_map, budget: Any = None, progress: bool = False):
    """The conforming Delaunay triangulation of a planar map's segments."""
    from .conforming import conforming_delaunay

    return conforming_delaunay(planar_map.points, planar_map.segments, budget=budget)


def encode(source: Any, profile: str = "compact", budget: Any = None, verify: bool = True,
           progress: bool = False, **read_options: Any) -> bytes:
    """Encode a planar map (or a GIS file / GeoDataFrame) as a .pmcdt stream.

    Parameters
    ----------
    source : PlanarMap, str, Path or GeoDataFrame
    profile : {"compact", "paper"}
    budget : optional
        Passed to `pmcdt.conforming_delaunay`: segments whose conforming
        would cost more are sent as explicit constraints.
    verify : bool
        Decode the stream again and check that it gives back the same map.
    **read_options
        `layer`, `id_field`, `precision`, `bits`, `snap`, ... as `pmcdt.read`.

    Returns
    -------
    bytes
    """
    pm = planar_map_of(source, **read_options)
    cf = triangulate(pm, budget=budget, progress=progress)
    return encode_stream(embed(pm, cf), profile=profile, verify=verify)


__all__ = ["DecodedMap", "decode", "encode", "planar_map_of", "triangulate"]
