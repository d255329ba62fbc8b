"""Noding every ring on the unit grid (GEOS snap rounding, fixed precision model)."""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray


def segments_of_lines(lines) -> NDArray[np.float64]:
    """The ``(S, 2, 2)`` segments of linear geometries (consecutive vertex pairs)."""
    parts = shapely.get_parts(np.atleast_1d(lines))
    parts = parts[~shapely.is_empty(parts)]
    if not len(parts):
        return np.empty((0, 2, 2))
    c, idx = shapely.get_coordinates(parts, return_index=True)
    same = idx[1:] == idx[:-1]
    return np.stack([c[:-1][same], c[1:][same]], axis=1)


def index_segments(seg: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Distinct points (sorted by x, y) and distinct segments ``a < b`` (sorted).

    Zero-length segments are dropped.

    Examples
    --------
    >>> import numpy as np
    >>> s = np.array([[[0, 0], [2, 0]], [[2, 0], [0, 0]], [[1, 1], [1, 1]]], float)
    >>> p, e = index_segments(s)
    >>> p.tolist(), e.tolist()
    ([[0, 0], [2, 0]], [[0, 1]])
    """
    s = np.rint(seg).astype(np.int64)
    if not len(s):
        return np.empty((0, 2), np.int64), np.empty((0, 2), np.int64)
    pts, inv = np.unique(s.reshape(-1, 2), axis=0, return_inverse=True)
    e = inv.reshape(-1, 2)
    e = e[e[:, 0] != e[:, 1]]
    e = np.sort(e, axis=1)
    e = np.unique(e, axis=0)
    used = np.zeros(len(pts), dtype=bool)
    used[e.ravel()] = True
    if not used.all():
        remap = np.cumsum(used) - 1
        pts, e = pts[used], remap[e]
    return pts.astype(np.int64), e.astype(np.int64)


def node_polygons(polys: NDArray[np.object_], method: str | None = None
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64], str]:
    """Node the boundaries of polygons (grid coordinates) into a planar segment graph.

    First the exact way: GEOS noding in floating point, kept when every vertex
    it produces is an integer (borders that coincide or meet at vertices, as in
    clean data): then nothing moves.  Otherwise (proper crossings at non-grid
    points) ``shapely.union_all(..., grid_size=1)``: GEOS OverlayNG with a
    fixed precision model, i.e. snap rounding — every crossing becomes a grid
    vertex and every segment passing within half a cell of a vertex is routed
    through it, so the output has no crossings, overlaps or T-junctions.  The
    result is validated exactly by :meth:`PlanarMap.check` either way.

    Returns
    -------
    points : (N, 2) int64, segments : (S, 2) int64, method : str
        ``method`` is ``"exact"`` or ``"snap rounding"``.
    """
    lines = shapely.boundary(polys[~shapely.is_empty(polys)])
    if not len(lines):
        return np.empty((0, 2), np.int64), np.empty((0, 2), np.int64), "exact"
    try:
        if method == "snap rounding":
            raise shapely.errors.GEOSException(method)
        noded = shapely.union_all(lines)
        seg = segments_of_lines(noded)
        if np.array_equal(seg, np.rint(seg)):
            return (*index_segments(seg), "exact")
    except shapely.errors.GEOSException:
        pass
    noded = shapely.union_all(lines, grid_size=1.0)
    return (*index_segments(segments_of_lines(noded)), "snap rounding")
