"""The whole pipeline, in order: read -> planar map -> conforming triangulation -> stream.

`Pipeline` holds the options of an encoding (read options, profile, budget,
verify) and runs the stages; the CLI, the server and `pmcdt.encode` all go
through it.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from .codec import PROFILES, DecodedMap, TriangulatedMap, decode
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
    """The conforming budget an encoding uses: ``"auto"`` chooses by the stream's cost model
    (docs/design.md, section 6): 0 in the compact profile (every segment that is not a
    Delaunay edge becomes a constraint), `PAPER_BUDGET` Steiner points a segment in the paper
    profile."""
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


@dataclass(frozen=True)
class Encoded:
    """One run of `Pipeline.encode`: the stream and what it was made from.

    Attributes
    ----------
    data : bytes
        The .pmcdt stream.
    planar_map : PlanarMap
        The map that was encoded (its ``report`` says what the read changed).
    triangulation : Conforming
        Its conforming triangulation.
    seconds : Mapping of str to float
        Wall time of each stage: ``read``, ``triangulate``, ``encode``.
    """

    data: bytes
    planar_map: Any
    triangulation: Any
    seconds: Mapping[str, float]

    @property
    def steiner(self) -> int:
        """Steiner points the triangulation added to the map's vertices."""
        return len(self.triangulation.points) - len(self.planar_map.points)

    @property
    def constraints(self) -> int:
        """Segments sent as explicit constraints."""
        return len(self.triangulation.constrained)


@dataclass(frozen=True)
class Pipeline:
    """The options of an encoding, and its stages.

    Parameters
    ----------
    profile : {"compact", "paper"}
    budget : "auto", None or int
        Steiner points allowed per segment (a segment that needs more is sent
        as an explicit constraint); ``"auto"`` lets the profile's cost model
        choose (`resolve_budget`); None conforms every segment.
    verify : bool
        Decode the stream again and check that it gives back the same map.
    read_options : mapping
        `layer`, `id_field`, `precision`, `bits`, `snap`, `progress`, ... as
        `pmcdt.read` (none when the source is a PlanarMap).

    Examples
    --------
    >>> Pipeline(profile="paper").triangulate_budget
    64
    >>> Pipeline(budget="many")
    Traceback (most recent call last):
    ...
    ValueError: budget must be 'auto', None or an integer >= 0, got 'many'
    """

    profile: str = "compact"
    budget: Any = "auto"
    verify: bool = True
    read_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {PROFILES}, got {self.profile!r}")
        resolve_budget(self.budget, self.profile)
        object.__setattr__(self, "read_options", MappingProxyType(dict(self.read_options)))

    @property
    def triangulate_budget(self) -> int | None:
        """The budget the triangulation uses (``"auto"`` resolved for the profile)."""
        return resolve_budget(self.budget, self.profile)

    def read(self, source: Any):
        """The planar map of `source` (a PlanarMap, a path or a GeoDataFrame)."""
        return planar_map_of(source, **self.read_options)

    def triangulate(self, planar_map):
        """The conforming Delaunay triangulation of the map within the budget."""
        return triangulate(planar_map, budget=self.triangulate_budget)

    def stream(self, tm: TriangulatedMap) -> bytes:
        """The stream of a triangulated map in this profile."""
        return encode_stream(tm, profile=self.profile, verify=self.verify)

    def encode(self, source: Any) -> Encoded:
        """Read, triangulate, embed and encode `source`, timing each stage."""
        t0 = time.perf_counter()
        pm = self.read(source)
        t1 = time.perf_counter()
        cf = self.triangulate(pm)
        t2 = time.perf_counter()
        data = self.stream(embed(pm, cf))
        t3 = time.perf_counter()
        seconds = {"read": t1 - t0, "triangulate": t2 - t1, "encode": t3 - t2}
        return Encoded(data, pm, cf, MappingProxyType(seconds))


def encode(source: Any, profile: str = "compact", budget: Any = "auto", verify: bool = True,
           **read_options: Any) -> bytes:
    """Encode a planar map (or a GIS file / GeoDataFrame) as a .pmcdt stream.

    Parameters
    ----------
    source : PlanarMap, str, Path or GeoDataFrame
    profile, budget, verify
        As `Pipeline`.
    **read_options
        `layer`, `id_field`, `precision`, `bits`, `snap`, `progress`, ... as
        `pmcdt.read`.

    Returns
    -------
    bytes
    """
    return Pipeline(profile, budget, verify, read_options).encode(source).data


__all__ = ["DecodedMap", "Encoded", "Pipeline", "decode", "encode", "planar_map_of",
           "resolve_budget", "triangulate"]
