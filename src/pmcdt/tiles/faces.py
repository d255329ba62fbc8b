"""Faces of a noded segment graph and, per segment, the face on each side (GEOS polygonize).

The tiles cut maps into new segment graphs whose faces they need; the planar-map build does
this in its compiled core for rings, not for a graph of segments with known sides.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from ..geometry import point_keys


def polygonize_segments(points: NDArray[np.int64], segments: NDArray[np.int64]
                        ) -> tuple[NDArray[np.object_], NDArray[np.int32]]:
    """Bounded faces of a noded graph and the face left and right of each segment.

    Parameters
    ----------
    points : (N, 2) int64, sorted by (x, y)
    segments : (S, 2) int64 point indices

    Returns
    -------
    faces : ndarray of shapely Polygons
        Bounded faces (shells counter-clockwise, holes clockwise), in the
        order GEOS ``polygonize`` returns them.
    side : (S, 2) int32
        Face index left and right of each segment directed ``a -> b``; -1 for
        the unbounded face and for both sides of a dangling or cut edge.

    Raises
    ------
    RuntimeError
        If GEOS reports rings it could not make into faces (input not noded).

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([[0, 0], [0, 1], [1, 0]])
    >>> faces, side = polygonize_segments(p, np.array([[0, 1], [0, 2], [1, 2]]))
    >>> len(faces), side.tolist()
    (1, [[-1, 0], [0, -1], [-1, 0]])
    """
    S = len(segments)
    side = np.full((S, 2), -1, dtype=np.int32)
    if S == 0:
        return np.empty(0, dtype=object), side
    lines = shapely.linestrings(points[segments].astype(np.float64))
    polys, _cuts, _dangles, invalid = shapely.polygonize_full(lines)
    if not shapely.is_empty(invalid):
        raise RuntimeError(f"polygonize found invalid rings: the graph is not noded ({invalid})")
    faces = shapely.get_parts(polys)
    faces = shapely.orient_polygons(faces, exterior_cw=False)
    rings, ring_face = shapely.get_rings(faces, return_index=True)
    c, ring_idx = shapely.get_coordinates(rings, return_index=True)
    same = ring_idx[1:] == ring_idx[:-1]
    keys = point_keys(points)
    ci = np.searchsorted(keys, point_keys(np.rint(c)))
    a, b = ci[:-1][same], ci[1:][same]
    fa = ring_face[ring_idx[:-1][same]]
    n = np.int64(len(points))
    seg_key = segments[:, 0] * n + segments[:, 1]
    order = np.argsort(seg_key)
    sk = seg_key[order]
    fwd = a < b
    lo, hi = np.where(fwd, a, b), np.where(fwd, b, a)
    pos = np.searchsorted(sk, lo * n + hi)
    if np.any(pos >= S) or np.any(sk[np.minimum(pos, S - 1)] != lo * n + hi):
        raise RuntimeError("a face boundary uses an edge that is not a segment")
    s = order[pos]
    col = np.where(fwd, 0, 1)  # face on the left of a->b: left of the segment if a<b
    if np.any(side[s, col] != -1) or len(np.unique(s * 2 + col)) != len(s):
        raise RuntimeError("two faces claim the same side of a segment")
    side[s, col] = fa
    return faces, side
