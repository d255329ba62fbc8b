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


def resolve_budget(budget: Any, profile: str) -> int | None:
    """The conforming budget an encoding uses: ``"auto"`` chooses by the stream's cost model.

    In the compact profile an explicit constraint between two consecutive nodes
    of the boundary walk costs a fraction of a bit (docs/format.md, section 4)
    while a Steiner point costs a node's bytes (about 1.4 bytes on the real
    maps), so every segment that is not already a Delaunay edge is sent as a
    constraint: budget 0.  Even the segments between nodes that are not
    consecutive (their constraint costs about 20 bits) cost more conformed:
    with a per-segment budget of 1, 2 or 3 Steiner points for them the compact
    geometry grew on every real map tried (counties-10m by 1.1-2.1 %).  The
    paper profile sends constraints as plain index pairs, so there segments are
    conformed, as in the paper, with a budget of `PAPER_BUDGET` Steiner points
    each: on every real map that is exactly the unbudgeted result, but a segment
    that cannot be conformed on the grid (a hair-thin wedge) or a thin corridor
    is sent as a constraint instead of failing the encoding.
    """
    if isinstance(budget, str):
        if budget != "auto":
            raise ValueError(f"budget must be 'auto', None or an integer >= 0, got {budget!r}")
        return 0 if profile == "compact" else PAPER_BUDGET
    return budget


#: Steiner points per segment that the paper profile allows by default.
PAPER_BUDGET = 64


def triangulate(planar_map, budget: Any = None):
    """The conforming Delaunay triangulation of a planar map's segments."""
    from .conforming import conforming_delaunay

    return conforming_delaunay(planar_map.points, planar_map.segments, budget=budget)


def encode(source: Any, profile: str = "compact", budget: Any = "auto", verify: bool = True,
           **read_options: Any) -> bytes:
    """Encode a planar map (or a GIS file / GeoDataFrame) as a .pmcdt stream.

    Parameters
    ----------
    source : PlanarMap, str, Path or GeoDataFrame
    profile : {"compact", "paper"}
    budget : "auto", None or int
        Passed to `pmcdt.conforming_delaunay` (Steiner points allowed per
        segment; a segment that needs more is sent as an explicit constraint).
        ``"auto"`` (the default) lets the profile's cost model choose (see
        `resolve_budget`); None conforms every segment.
    verify : bool
        Decode the stream again and check that it gives back the same map.
    **read_options
        `layer`, `id_field`, `precision`, `bits`, `snap`, ... as `pmcdt.read`.

    Returns
    -------
    bytes
    """
    pm = planar_map_of(source, **read_options)
    cf = triangulate(pm, budget=resolve_budget(budget, profile))
    return encode_stream(embed(pm, cf), profile=profile, verify=verify)


__all__ = ["DecodedMap", "decode", "encode", "planar_map_of", "resolve_budget", "triangulate"]
