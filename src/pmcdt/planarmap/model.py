"""The planar map: grid, vertices, noded segments, faces, features; exact validation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from ..codec.grid import Grid  # the codec's type, re-exported here
from ..geometry import GRID_LIMIT  # noqa: F401  (re-exported: 30 bits per axis)
from .report import Report


class PackedPolygons:
    """Polygons kept as their WKB records in one buffer: 16 bytes a vertex and a few per ring,
    where a shapely geometry costs a GEOS object per polygon and ring besides (the quantized
    input of a big map would hold about three times the memory).  Read back on demand, as
    they went in (type, ring order and orientation, coordinates).

    Indexing with an int gives one shapely geometry, with anything else a `PackedPolygons` of
    those rows; ``np.asarray`` (and so every shapely function) gives the object array.

    Examples
    --------
    >>> import shapely, numpy as np
    >>> p = PackedPolygons(np.array([shapely.box(0, 0, 1, 1), shapely.Polygon()]))
    >>> len(p), p[0].area, p[1].is_empty, shapely.area(p).tolist()
    (2, 1.0, True, [1.0, 0.0])
    """

    def __init__(self, geometries: NDArray[np.object_] | None = None):
        geoms = np.asarray(geometries if geometries is not None else [], dtype=object)
        wkb = shapely.to_wkb(geoms, output_dimension=3, byte_order=1, flavor="iso")
        if len(wkb) and shapely.is_missing(wkb).any():
            raise ValueError("PackedPolygons: a missing geometry (use an empty Polygon)")
        self.offsets = np.zeros(len(wkb) + 1, dtype=np.int64)
        np.cumsum(np.fromiter(map(len, wkb), dtype=np.int64, count=len(wkb)), out=self.offsets[1:])
        self.buffer = np.frombuffer(b"".join(wkb), dtype=np.uint8) if len(wkb) else \
            np.empty(0, dtype=np.uint8)

    @classmethod
    def from_records(cls, records: NDArray[np.object_]) -> PackedPolygons:
        """Packed from WKB records (bytes), as they are."""
        out = cls()
        out.offsets = np.zeros(len(records) + 1, dtype=np.int64)
        np.cumsum(np.fromiter(map(len, records), dtype=np.int64, count=len(records)),
                  out=out.offsets[1:])
        if len(records):
            out.buffer = np.frombuffer(b"".join(records), dtype=np.uint8)
        return out

    def records(self) -> NDArray[np.object_]:
        """The WKB record (bytes) of each polygon."""
        return self._records(np.arange(len(self)))

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def _records(self, rows: NDArray[np.int64]) -> NDArray[np.object_]:
        out = np.empty(len(rows), dtype=object)
        buf, off = self.buffer, self.offsets
        out[:] = [buf[off[k]:off[k + 1]].tobytes() for k in rows.tolist()]
        return out

    def __getitem__(self, key):
        if isinstance(key, (int, np.integer)):
            return shapely.from_wkb(self._records(np.arange(len(self))[[key]]))[0]
        return PackedPolygons.from_records(self._records(np.arange(len(self))[key]))

    def __array__(self, dtype=None, copy=None) -> NDArray[np.object_]:
        geoms = shapely.from_wkb(self._records(np.arange(len(self))))
        return geoms if dtype is None else geoms.astype(dtype)

    def __iter__(self):
        return iter(np.asarray(self))


@dataclass
class Features:
    """The features of the map: ids, attributes and their quantized input polygons.

    Attributes
    ----------
    ids : ndarray of object
        One id per feature, unique (ints or strings).  Feature index ``k`` of
        every other array refers to ``ids[k]``.
    columns : dict of str to ndarray
        Every attribute column of the source, restricted to the kept features,
        in source order (dtype as read).
    id_field : str or None
        The column the ids come from, or None (TopoJSON ``id`` or row index).
    id_source : str
        How the ids were chosen (e.g. ``"column 'id'"``, ``"row index"``).
    rows : ndarray of int64
        The input row of each feature (dropped rows are absent).
    input_polygons : PackedPolygons or ndarray of shapely geometries
        Each feature's input polygon quantized onto the grid (grid coordinates,
        valid, snapped when ``snap > 0``), *before* the overlap rule; `pmcdt.read`
        keeps them packed (``np.asarray`` gives the geometries).
    source : str
        Where the features came from.
    layer : str or None
        The layer or TopoJSON object read.
    """

    ids: NDArray[np.object_]
    columns: dict[str, NDArray]
    id_field: str | None
    id_source: str
    rows: NDArray[np.int64]
    input_polygons: PackedPolygons | NDArray[np.object_]
    source: str = ""
    layer: str | None = None

    def __len__(self) -> int:
        return len(self.ids)

    def index_of(self, feature_id) -> int:
        """The feature index of an id (raises KeyError when absent)."""
        hits = np.flatnonzero([i == feature_id for i in self.ids])
        if not len(hits):
            raise KeyError(feature_id)
        return int(hits[0])


@dataclass
class PlanarMap:
    """A polygon partition on the integer grid, ready for a conforming triangulation.

    Attributes
    ----------
    grid : Grid
        The grid (origin, scale, CRS, lossless flag, how it was chosen).
    points : ndarray, shape (N, 2), int64
        Grid coordinates of the vertices, distinct, sorted by (x, y), each in
        ``[0, 2**30)``.  Only vertices of map segments are kept.
    segments : ndarray, shape (S, 2), int32
        Map edges as point indices ``(a, b)`` with ``a < b``, sorted.  Noded:
        no two segments cross, overlap or touch except at a shared endpoint, no
        vertex lies inside a segment, no duplicates, no zero length.  Only
        edges with different features on their two sides are kept.
    segment_faces : ndarray, shape (S, 2), int32
        Feature index on the left and on the right of each segment, walking
        from ``points[a]`` to ``points[b]``; -1 for a gap or the outside.
        The two always differ.
    segment_face_ids : ndarray, shape (S, 2), int32
        Face index (into ``face_feature``) left and right; -1 for the unbounded
        outside.
    face_feature : ndarray, shape (F,), int32
        Feature index of each face (a connected region bounded by segments),
        -1 for a gap.  The unbounded outside is not a face.
    face_area : ndarray, shape (F,), float64
        Area of each face in grid cells (exact: a half-integer sum).
    features : Features
        Ids, attributes, input polygons.
    report : Report
        Gaps, overlaps, collapsed and dropped features, snapping, noding.

    Examples
    --------
    >>> import shapely, numpy as np
    >>> import geopandas  # doctest: +SKIP
    >>> from pmcdt.planarmap import build_from_polygons
    >>> pm = build_from_polygons([shapely.box(0, 0, 2, 2), shapely.box(2, 0, 4, 2)])
    >>> pm.check()
    >>> len(pm.points), len(pm.segments), pm.face_feature.tolist()
    (6, 7, [0, 1])
    """

    grid: Grid
    points: NDArray[np.int64]
    segments: NDArray[np.int32]
    segment_faces: NDArray[np.int32]
    segment_face_ids: NDArray[np.int32]
    face_feature: NDArray[np.int32]
    face_area: NDArray[np.float64]
    features: Features
    report: Report = field(default_factory=Report)

    def __post_init__(self) -> None:
        # Point indices are int32 everywhere (docs/design.md, section 5), whoever built the map.
        self.segments = np.asarray(self.segments, dtype=np.int32)

    # ------------------------------------------------------------------ views
    @property
    def n_features(self) -> int:
        """Number of features."""
        return len(self.features)

    def face_polygons(self) -> NDArray[np.object_]:
        """Each face as a shapely Polygon in grid coordinates (holes included), in face order."""
        from .arrangement import face_polygons

        return face_polygons(self.points, self.segments, self.segment_face_ids,
                             len(self.face_feature))

    def feature_polygons(self, crs: bool = False) -> NDArray[np.object_]:
        """Each feature's (multi)polygon after the overlap rule.

        Parameters
        ----------
        crs : bool
            False (default): grid coordinates (exact integers); True: CRS
            coordinates through :meth:`Grid.to_crs_coords`.

        Returns
        -------
        ndarray of shapely geometries, one per feature (a Polygon when the
        feature is one face, else a MultiPolygon of its faces; an empty Polygon
        for a row kept with an empty geometry).
        """
        faces = self.face_polygons()
        out = np.empty(self.n_features, dtype=object)
        out[:] = [shapely.Polygon()] * self.n_features  # rows kept with an empty geometry
        order = np.argsort(self.face_feature, kind="stable")
        ff = self.face_feature[order]
        starts = np.searchsorted(ff, np.arange(self.n_features))
        ends = np.searchsorted(ff, np.arange(self.n_features), side="right")
        for k in np.flatnonzero(ends > starts):
            parts = faces[order[starts[k]:ends[k]]]
            out[k] = parts[0] if len(parts) == 1 else shapely.multipolygons(list(parts))
        if crs:
            g = self.grid
            out = shapely.transform(out, lambda c: g.to_crs_coords(c))
        return out

    def to_crs_coords(self, ij: ArrayLike | None = None) -> NDArray[np.float64]:
        """CRS coordinates of grid indices (default: of :attr:`points`)."""
        return self.grid.to_crs_coords(self.points if ij is None else ij)

    # ------------------------------------------------------------- validation
    def check(self) -> None:
        """Validate the map exactly, in integer arithmetic.

        Checks that points are distinct and on the grid; segments are valid
        indices, sorted ``a < b``, distinct and of non-zero length; no two
        segments cross, overlap or touch other than at shared endpoints and no
        point lies inside a segment (exact 64-bit orientations); the labels are
        consistent around every vertex (the region between two consecutive
        segments has one face and one feature); every segment separates two
        different features; faces map to features consistently; and every face
        has the positive area recorded, from exact integer sums.

        Raises
        ------
        ValueError
            Naming the first offending points, segments or faces.
        """
        from .validate import check_planar_map

        check_planar_map(self)

    def __repr__(self) -> str:
        return (f"PlanarMap({self.n_features} features, {len(self.points)} points,"
                f" {len(self.segments)} segments, {len(self.face_feature)} faces; {self.grid})")
