"""Validated geometry API over the compiled core: numpy in, numpy out.

Every function takes points on the integer grid of docs/design.md: an
``(N, 2)`` array of integers in ``[0, 2**30)``.  Coordinates of that size keep
every predicate exact in 64- and 128-bit integer arithmetic, so no decision in
pmcdt ever depends on floating-point rounding.

Every triangle array of pmcdt follows one convention (docs/design.md, "API
conventions"): counter-clockwise, each row starting at its smallest index, the
rows sorted; every index array is int32.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = ["GRID_LIMIT", "as_grid_points", "as_index_pairs", "as_triangles", "canonicalize",
           "delaunay", "delaunay_edges", "normalize_triangles", "triangle_edges"]

#: Exclusive upper bound of a grid coordinate (30 bits per axis).
GRID_LIMIT = 1 << 30

_MAX_LISTED = 5


def _name_indices(rows: NDArray[np.intp]) -> str:
    listed = ", ".join(str(int(i)) for i in rows[:_MAX_LISTED])
    more = f" and {len(rows) - _MAX_LISTED} more" if len(rows) > _MAX_LISTED else ""
    return f"{listed}{more}"


def as_grid_points(points: ArrayLike, name: str = "points") -> NDArray[np.int32]:
    """Validate grid points and return them as a C-contiguous ``(N, 2)`` int32 array.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` integer coordinates in ``[0, 2**30)``.  Floating-point input
        is accepted when every value is an exact integer.

    Raises
    ------
    ValueError
        On a wrong shape, a non-numeric dtype, NaN or infinite values,
        non-integer values or coordinates outside ``[0, 2**30)``; the message
        names the offending rows.

    Examples
    --------
    >>> as_grid_points([[0, 0], [3, 4]]).dtype
    dtype('int32')
    >>> as_grid_points([[0.5, 1]])
    Traceback (most recent call last):
    ...
    ValueError: points: non-integer coordinates at rows 0
    """
    a = np.asarray(points)
    if a.ndim != 2 or a.shape[1] != 2:
        if a.size == 0:
            return np.empty((0, 2), dtype=np.int32)
        raise ValueError(f"{name}: expected an (N, 2) array, got shape {a.shape}")
    if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer)
                                   or np.issubdtype(a.dtype, np.floating)):
        raise ValueError(f"{name}: expected integer coordinates, got dtype {a.dtype}")
    if np.issubdtype(a.dtype, np.floating):
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if len(bad):
            raise ValueError(f"{name}: NaN or infinite coordinates at rows {_name_indices(bad)}")
        bad = np.flatnonzero((a != np.floor(a)).any(axis=1))
        if len(bad):
            raise ValueError(f"{name}: non-integer coordinates at rows {_name_indices(bad)}")
    bad = np.flatnonzero(((a < 0) | (a >= GRID_LIMIT)).any(axis=1))
    if len(bad):
        raise ValueError(
            f"{name}: coordinates outside [0, 2**30) at rows {_name_indices(bad)} "
            f"(first: {a[bad[0]].tolist()})")
    return np.ascontiguousarray(a, dtype=np.int32)


def as_index_pairs(pairs: ArrayLike, n_points: int, name: str = "segments",
                   row: str = "rows") -> NDArray[np.int32]:
    r"""Validate ``(S, 2)`` point-index pairs (segments, constraints) as C-contiguous int32.

    Raises `ValueError` on a wrong shape, a non-integer dtype or an index outside
    ``[0, n_points)``, naming the offending `row`\ s.

    Examples
    --------
    >>> as_index_pairs([[0, 1], [1, 2]], 3).tolist()
    [[0, 1], [1, 2]]
    >>> as_index_pairs([[0, 3]], 3)
    Traceback (most recent call last):
    ...
    ValueError: segments: point index outside [0, 3) at rows 0 (first: [0, 3])
    """
    a = np.asarray(pairs)
    if a.size == 0:
        return np.empty((0, 2), dtype=np.int32)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name}: expected an (S, 2) array, got shape {a.shape}")
    if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name}: expected integer point indices, got dtype {a.dtype}")
    bad = np.flatnonzero(((a < 0) | (a >= n_points)).any(axis=1))
    if len(bad):
        raise ValueError(f"{name}: point index outside [0, {n_points}) at {row} "
                         f"{_name_indices(bad)} (first: {a[bad[0]].tolist()})")
    return np.ascontiguousarray(a, dtype=np.int32)


def delaunay(points: ArrayLike) -> NDArray[np.int32]:
    """Canonical Delaunay triangulation of distinct grid points.

    The triangulation is the unique one of docs/design.md: every edge is
    locally Delaunay under the exact in-circle test, with cocircular ties
    broken by the lexicographic symbolic perturbation (the rule of CGAL's
    ``Delaunay_triangulation_2``).  It depends only on the point set, never on
    the input order.  Collinear points on the hull are all vertices and no
    triangle is degenerate.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` distinct integer coordinates in ``[0, 2**30)``.

    Returns
    -------
    ndarray of int32, shape (M, 3)
        Triangles as indices into `points` in the one convention
        (counter-clockwise, starting at the smallest index, rows sorted);
        ``M = 2N - h - 2`` with ``h`` the number of points on the hull.  Empty
        ``(0, 3)`` when there are fewer than 3 points or all are collinear.

    Raises
    ------
    ValueError
        For invalid coordinates (see `as_grid_points`) or duplicate points
        (the message names both indices).

    Examples
    --------
    Four cocircular points: the diagonal avoids the lexicographically largest
    point, (4, 4).

    >>> delaunay([[0, 0], [4, 0], [0, 4], [4, 4]]).tolist()
    [[0, 1, 2], [1, 3, 2]]

    No points, or collinear ones, have no triangle:

    >>> delaunay([]).shape, delaunay([[0, 0], [1, 1], [2, 2]]).shape
    ((0, 3), (0, 3))
    >>> delaunay([[0, 0], [1, 0], [0, 1], [1, 0]])
    Traceback (most recent call last):
    ...
    ValueError: duplicate points: 1 and 3 are both (1, 0)
    """
    return _core.delaunay(as_grid_points(points))


def delaunay_edges(points: ArrayLike) -> NDArray[np.int32]:
    """Edges of the canonical Delaunay triangulation, in the order the edge bits use.

    Returns
    -------
    ndarray of int32, shape (E, 2)
        ``(from, to)`` with ``from < to``, sorted by ``(from, to)``.

    Examples
    --------
    >>> delaunay_edges([[0, 0], [4, 0], [0, 4], [4, 4]]).tolist()
    [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
    """
    return _core.delaunay_edges(as_grid_points(points))


def as_triangles(triangles: ArrayLike, n_points: int) -> NDArray[np.int32]:
    """Validate ``(M, 3)`` vertex indices into `n_points` points as C-contiguous int32.

    >>> as_triangles([[0, 1, 3]], 3)
    Traceback (most recent call last):
    ...
    ValueError: triangles: vertex index outside [0, 3) at rows 0
    """
    t = np.asarray(triangles)
    if t.size == 0:
        return np.empty((0, 3), dtype=np.int32)
    if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"triangles: expected an (M, 3) integer array, got shape {t.shape} "
                         f"and dtype {t.dtype}")
    bad = np.flatnonzero(((t < 0) | (t >= n_points)).any(axis=1))
    if len(bad):
        raise ValueError(f"triangles: vertex index outside [0, {n_points}) at rows "
                         f"{_name_indices(bad)}")
    return np.ascontiguousarray(t, dtype=np.int32)


def triangle_edges(triangles: ArrayLike, n_points: int) -> NDArray[np.int32]:
    """Undirected edges of a triangle list, ``from < to``, sorted by ``(from, to)``."""
    return _core.triangle_edges(as_triangles(triangles, n_points), int(n_points))


@dataclass(frozen=True)
class Normalized:
    """Result of `normalize_triangles`.

    Attributes
    ----------
    triangles : ndarray of int32, shape (M, 3)
        In the one convention.
    order : ndarray of int32, shape (M,)
        Row ``k`` of `triangles` is row ``order[k]`` of the input, rotated.
    halfedges : ndarray of int32, shape (3 M,) or None
        The input's half-edge twins renumbered for `triangles` (None when none were given).
    """

    triangles: NDArray[np.int32]
    order: NDArray[np.int32]
    halfedges: NDArray[np.int32] | None


def normalize_triangles(triangles: ArrayLike, halfedges: ArrayLike | None = None) -> Normalized:
    """Triangles in the one convention, for triangles relabelled or from elsewhere.

    Each row is rotated to start at its smallest index (the orientation is
    kept) and the rows are sorted; half-edge twins (of half-edge ``3 t + i``,
    from vertex ``i`` of triangle ``t`` to the next, or -1) follow the rows.

    Examples
    --------
    The two triangles of a square, rows swapped and rotated; their shared edge
    is half-edges 2 and 5, then 5 and 1:

    >>> r = normalize_triangles([[1, 3, 2], [2, 0, 1]], [-1, -1, 5, -1, -1, 2])
    >>> r.triangles.tolist(), r.order.tolist(), r.halfedges.tolist()
    ([[0, 1, 2], [1, 3, 2]], [1, 0], [-1, 5, -1, -1, -1, 1])
    >>> normalize_triangles([]).triangles.shape
    (0, 3)
    """
    t = as_triangles(triangles, GRID_LIMIT)
    h = np.empty(0, dtype=np.int32) if halfedges is None else np.asarray(halfedges).ravel()
    tri, order, twins = _core.normalize_triangles(t, np.ascontiguousarray(h, dtype=np.int32))
    return Normalized(tri, order, None if halfedges is None else twins)


def edge_keys(edges: ArrayLike) -> NDArray[np.int64]:
    """One int64 per undirected edge, ``min << 32 | max``: edges as sortable, searchable keys.

    >>> edge_keys([[3, 1], [1, 3], [0, 2]]).tolist()
    [4294967299, 4294967299, 2]
    """
    e = np.asarray(edges).reshape(-1, 2)
    a, b = e[:, 0].astype(np.int64), e[:, 1].astype(np.int64)
    return (np.minimum(a, b) << 32) | np.maximum(a, b)  # np.sort(axis=1) is 5x slower


def point_keys(points: ArrayLike) -> NDArray[np.int64]:
    """One int64 per grid point, ``x * 2**31 + y``: sorted points give sorted keys.

    >>> point_keys([[0, 5], [1, 0]]).tolist()
    [5, 2147483648]
    """
    p = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    return p[:, 0] * (1 << 31) + p[:, 1]


def unique_keys(keys: ArrayLike) -> NDArray[np.int64]:
    """Sorted distinct int64 keys: `np.unique` by sorting (numpy 2.4's hash-based unique took
    about 80 ms for 300,000 edge keys, a radix sort 2 ms).

    >>> unique_keys([5, 3, 5, 1]).tolist()
    [1, 3, 5]
    """
    k = np.sort(np.asarray(keys, dtype=np.int64).ravel())
    return k[np.r_[True, k[1:] != k[:-1]]] if len(k) else k


def keys_in(keys: ArrayLike, table: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Which of `keys` are in `table` (sorted distinct keys, as from `unique_keys`): `np.isin`
    by binary search, fastest when `keys` are sorted too (as the keys of sorted edges are).

    >>> keys_in([1, 4, 5], unique_keys([5, 1, 3])).tolist()
    [True, False, True]
    """
    keys = np.asarray(keys, dtype=np.int64)
    if len(table) == 0:
        return np.zeros(keys.shape, dtype=bool)
    i = np.searchsorted(table, keys)
    np.minimum(i, len(table) - 1, out=i)
    return table[i] == keys


def canonicalize(points: ArrayLike, triangles: ArrayLike) -> NDArray[np.int32]:
    """Turn any valid triangulation of the points into the canonical Delaunay one.

    A client that triangulates with another library (scipy, Triangle,
    delaunator, ...) calls this to land on exactly the triangles of
    `delaunay`: the input is checked exactly to be a triangulation of the
    convex hull using every point, then Lawson-flipped with the canonical
    in-circle test.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` distinct grid points.
    triangles : array_like
        ``(M, 3)`` vertex indices; clockwise triangles are accepted.

    Returns
    -------
    ndarray of int32, shape (M, 3)
        Exactly ``delaunay(points)``.

    Raises
    ------
    ValueError
        When `triangles` is not a triangulation of the points: the message
        names the degenerate or overlapping triangle, the edge that is neither
        shared nor on the convex hull, or the point left out.

    Examples
    --------
    The other diagonal of the square flips to the canonical one:

    >>> pts = [[0, 0], [4, 0], [0, 4], [4, 4]]
    >>> canonicalize(pts, [[0, 1, 3], [0, 3, 2]]).tolist()
    [[0, 1, 2], [1, 3, 2]]
    >>> canonicalize(pts, [[0, 1, 3]])
    Traceback (most recent call last):
    ...
    ValueError: not a triangulation of the points: point 2 is not a vertex of any triangle
    >>> canonicalize([], []).shape
    (0, 3)
    """
    p = as_grid_points(points)
    return _core.canonicalize(p, as_triangles(triangles, len(p)))
