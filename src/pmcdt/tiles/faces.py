"""Faces of a noded segment graph and, per segment, the face on each side.

The constrained Delaunay triangulation of the segments is a decomposition of the graph's
faces: the triangles connected without crossing a segment (the compiled flood fill
`_core.label_regions`) make up one face, and the triangle on either side of a segment gives
that side's face.  All of it is exact on the integer grid, in the compiled core.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..constrained import DelaunayMesh
from ..geometry import edge_keys, keys_in, unique_keys


def face_sides(points: NDArray[np.int64], segments: NDArray[np.int64]
               ) -> tuple[NDArray[np.int64], NDArray[np.int32]]:
    """Bounded faces of a noded graph (twice their areas) and the face left and right of each
    segment.

    Parameters
    ----------
    points : (N, 2) int64
        Distinct grid points.
    segments : (S, 2) int64
        Point indices; segments meet only at their end points.

    Returns
    -------
    area2 : (F,) int64
        Twice the area of every bounded face (face ``f`` is row ``f``).
    side : (S, 2) int32
        Face left and right of each segment directed ``a -> b``; -1 for the unbounded face
        and for both sides of a segment with the same face on both (a dangling or cut edge).

    Raises
    ------
    ValueError
        If two segments cross or a segment runs through a point (the graph is not noded).

    Examples
    --------
    >>> p = np.array([[0, 0], [0, 1], [1, 0], [5, 5]])
    >>> area2, side = face_sides(p, np.array([[0, 1], [0, 2], [1, 2], [2, 3]]))
    >>> area2.tolist(), side.tolist()
    ([1], [[-1, 0], [0, -1], [-1, 0], [-1, -1]])
    """
    seg = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    side = np.full((len(seg), 2), -1, dtype=np.int32)
    mesh = DelaunayMesh(points)
    if len(seg) == 0 or len(mesh.triangles) == 0:  # collinear: no bounded face
        return np.empty(0, dtype=np.int64), side
    mesh.constrain(seg)
    tri = mesh.triangles
    edges, _ = mesh.edges()
    seg_keys = unique_keys(edge_keys(seg))
    marked = np.ascontiguousarray(keys_in(edge_keys(edges), seg_keys).astype(np.uint8))
    region, n_regions = _core.label_regions(tri, edges, marked, len(points))

    # Half-edge 3t + i runs from vertex i of triangle t to the next; t lies on its left.
    a = tri.reshape(-1).astype(np.int64)
    b = tri[:, [1, 2, 0]].reshape(-1).astype(np.int64)
    # A region reaching the hull across an edge that is no segment is the unbounded face.
    hull = np.flatnonzero(mesh.halfedges == -1)
    open_hull = hull[~keys_in(edge_keys(np.stack([a[hull], b[hull]], axis=1)), seg_keys)]
    bounded = np.ones(n_regions, dtype=bool)
    bounded[region[open_hull // 3]] = False
    face_of_region = np.where(bounded, np.cumsum(bounded) - 1, -1)
    tri_face = face_of_region[region]

    p = np.asarray(points, dtype=np.int64)
    d1, d2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    tri_area2 = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    area2 = np.zeros(int(bounded.sum()), dtype=np.int64)
    inside = tri_face >= 0
    np.add.at(area2, tri_face[inside], tri_area2[inside])

    he_keys = (a << 32) | b
    order = np.argsort(he_keys)
    sorted_keys = he_keys[order]
    for col, (x, y) in enumerate(((seg[:, 0], seg[:, 1]), (seg[:, 1], seg[:, 0]))):
        want = (x << 32) | y
        pos = np.minimum(np.searchsorted(sorted_keys, want), len(sorted_keys) - 1)
        hit = sorted_keys[pos] == want
        side[hit, col] = tri_face[order[pos[hit]] // 3]
    side[side[:, 0] == side[:, 1]] = -1
    return area2, side
