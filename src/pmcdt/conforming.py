"""Conforming Delaunay triangulation of planar straight-line graphs on the grid.

Every input segment becomes a chain of edges of the canonical Delaunay
triangulation (docs/design.md): the server side of the pmcdt
codec.  The compiled core does the work; this module validates the arrays
and wraps the result.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .geometry import GRID_LIMIT, as_grid_points, as_index_pairs

__all__ = ["Conforming", "conforming_delaunay", "node_segments", "validate_segments",
           "verify_conforming"]


@dataclass(frozen=True)
class Conforming:
    """Result of `conforming_delaunay`.

    Attributes
    ----------
    points : ndarray of int64, shape (N + K, 2)
        The N input points, unchanged and in order, then the K Steiner points
        (grid points).
    triangles : ndarray of int32, shape (M, 3)
        The canonical Delaunay triangulation of `points`: exactly
        ``pmcdt.delaunay(points)``.  With constrained segments, the canonical
        constrained Delaunay triangulation with their chain edges as
        constraints (``pmcdt.constrained_delaunay``).
    chain_offsets : ndarray of int32, shape (S + 1,)
    chain_nodes : ndarray of int32
        CSR node chains: segment ``i`` runs through
        ``chain_nodes[chain_offsets[i]:chain_offsets[i + 1]]``, from its first
        to its second endpoint; consecutive nodes are joined by an edge of
        `triangles`.
    steiner_segment : ndarray of int32, shape (K,)
        The segment each Steiner point lies on (``points[N + k]`` is on
        segment ``steiner_segment[k]``).
    constrained : ndarray of int32, shape (C,)
        Segments kept as explicit constraints, sorted (empty: every segment
        is conformed; only a `budget` makes constraints).
    """

    points: NDArray[np.int64]
    triangles: NDArray[np.int32]
    chain_offsets: NDArray[np.int32]
    chain_nodes: NDArray[np.int32]
    steiner_segment: NDArray[np.int32]
    constrained: NDArray[np.int32]

    @property
    def n_steiner(self) -> int:
        """Number of Steiner points K."""
        return len(self.steiner_segment)

    def chain(self, i: int) -> NDArray[np.int32]:
        """The node chain of segment `i`, from its first to its second endpoint."""
        return self.chain_nodes[self.chain_offsets[i]:self.chain_offsets[i + 1]]


def _as_segments(segments: ArrayLike, n_points: int) -> NDArray[np.int32]:
    return as_index_pairs(segments, n_points, "segments", row="segments")


def validate_segments(points: ArrayLike, segments: ArrayLike) -> None:
    """Check that points and segments form a planar straight-line graph.

    Raises
    ------
    ValueError
        Naming the offending points or segments: duplicate points, index out
        of range, zero-length or duplicate segments, crossing or overlapping
        segments, a point on the interior of a segment.

    Examples
    --------
    >>> validate_segments([[0, 0], [4, 4], [0, 4], [4, 0]], [[0, 1], [2, 3]])
    Traceback (most recent call last):
    ...
    ValueError: segments 0 and 1 cross (use node_segments to node them)
    """
    p = as_grid_points(points)
    _core.validate_pslg(p, _as_segments(segments, len(p)))


def conforming_delaunay(points: ArrayLike, segments: ArrayLike, budget: ArrayLike | None = None,
                        verify: bool = False, max_steiner: int | None = None) -> Conforming:
    """Conforming Delaunay triangulation of a planar straight-line graph on the grid.

    Adds Steiner points (grid points) until every segment is a chain of edges
    of the canonical Delaunay triangulation of all points.  A chain edge only
    has to be a Delaunay edge (the angles opposite it sum to at most 180
    degrees), so far fewer points are needed than for Gabriel-style
    conforming.  A missing piece is split at the projection of the vertex
    that blocks it most (it then lies outside the diametral circles of both
    halves), or, on segments meeting another at less than a degree, at
    concentric shells (powers of two from the shared vertex, so that the
    splits of the two segments line up) and midpoints; the point is rounded
    to the nearest usable grid point within one cell of the segment.  A final
    pass deletes every Steiner point whose two pieces can merge into one
    Delaunay edge (an exact test on the point's cavity).

    Grid rounding bends a chain off its segment by up to one cell.  No vertex
    is ever allowed into the region between a segment and its chain (a split
    point that would break this is not used), which, with chains made of
    Delaunay edges, is what makes straightening the chains give back the input
    graph.  Work is bounded (`max_steiner`); a piece with no usable grid point
    is reported, or with a `budget` kept as a constraint, never retried
    forever.

    Guarantees (checked exactly with ``verify=True``): consecutive chain
    nodes are joined by an edge of `triangles`; every Steiner point is within
    one grid cell of its segment and the chain advances strictly along it; no
    point lies in the region between a segment and its chain, so
    straightening the chains gives back the input graph exactly.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` distinct integer coordinates in ``[0, 2**30)``.
    segments : array_like
        ``(S, 2)`` point indices; the segments must only meet at common
        endpoints (see `node_segments` to repair input that does not).
    budget : int or array_like of int, optional
        Steiner points allowed per segment (the cost model: a Steiner point
        costs about a node's bytes in the stream, an explicit edge a few
        bits), the same for all or one per segment (-1: conform that
        segment whatever it takes).  A segment that would need more stays an
        explicit constraint,
        listed in ``constrained`` with the chain ``[a, b]``, and `triangles`
        is then the canonical *constrained* Delaunay triangulation of all
        points with those segments (``pmcdt.constrained_delaunay``).  Thin
        corridors need this.  Default: every segment is conformed.
    verify : bool
        Check every guarantee exactly before returning (about doubles the
        time) and raise ``RuntimeError`` if one fails.  The cheap one, that
        consecutive chain nodes are joined by triangle edges, is always
        checked (linear, about 1 ms on counties-10m).
    max_steiner : int, optional
        Bound on the Steiner points inserted; default ``16 (N + S) + 4096``.
        Thin corridors (two segments running one cell apart for a long way)
        can need millions: the call then raises instead of running away.

    Returns
    -------
    Conforming

    Raises
    ------
    ValueError
        For invalid points or segments, naming them (see `validate_segments`).
    RuntimeError
        Without a budget: naming the segments that cannot be conformed on
        the grid (no grid point within one cell keeps the topology: refine
        the grid or pass a budget), or when `max_steiner` is exceeded.

    Examples
    --------
    A segment that the Delaunay triangulation of its four points lacks (the
    short diagonal from (5, 1) to (5, 3) wins) gets one Steiner point, or,
    with a budget of 0, stays an explicit constraint:

    >>> r = conforming_delaunay([[0, 2], [10, 2], [5, 3], [5, 1]], [[0, 1]])
    >>> r.points[4:].tolist(), r.chain(0).tolist()
    ([[5, 2]], [0, 4, 1])
    >>> r.triangles.tolist()
    [[0, 3, 4], [0, 4, 2], [1, 2, 4], [1, 4, 3]]
    >>> c = conforming_delaunay([[0, 2], [10, 2], [5, 3], [5, 1]], [[0, 1]], budget=0)
    >>> c.constrained.tolist(), c.n_steiner, c.triangles.tolist()
    ([0], 0, [[0, 1, 2], [0, 3, 1]])

    Empty input gives an empty result; segments need a triangulation, which
    collinear points do not have; duplicate points are named:

    >>> conforming_delaunay([], []).triangles.shape
    (0, 3)
    >>> conforming_delaunay([[0, 0], [1, 1], [2, 2]], [[0, 1], [1, 2]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: conforming: the points are all collinear (or fewer than 3): ...
    >>> conforming_delaunay([[0, 0], [1, 1], [0, 0]], [[0, 1]])
    Traceback (most recent call last):
    ...
    ValueError: duplicate points: 0 and 2 are both (0, 0)
    """
    p = as_grid_points(points)
    s = _as_segments(segments, len(p))
    cap = -1 if max_steiner is None else int(max_steiner)
    if max_steiner is not None and cap < 0:
        raise ValueError(f"max_steiner must be >= 0, got {max_steiner}")
    b, per_segment = _as_budget(budget, len(s))
    pts, tri, off, nodes, sseg, cons = _core.conforming(
        p, s, max_steiner=cap, verify=bool(verify), budget=b, segment_budget=per_segment)
    return Conforming(points=pts, triangles=tri, chain_offsets=off,
                      chain_nodes=nodes, steiner_segment=sseg, constrained=cons)


def _as_budget(budget: Any, n_segments: int) -> tuple[int, NDArray[np.int64]]:
    """(scalar budget, per-segment budgets or an empty array), validated."""
    empty = np.empty(0, dtype=np.int64)
    if budget is None:
        return -1, empty
    if np.ndim(budget) == 0:
        b = int(budget)
        if b < 0 or b != budget:
            raise ValueError(f"budget must be a non-negative integer, got {budget!r}")
        return b, empty
    arr = np.asarray(budget)
    if arr.shape != (n_segments,) or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"a per-segment budget must be {n_segments} integers (one per "
                         f"segment), got shape {arr.shape} of {arr.dtype}")
    bad = np.flatnonzero(arr < -1)
    if len(bad):
        raise ValueError(f"per-segment budgets must be >= 0, or -1 to conform the segment; "
                         f"segment {int(bad[0])} has {int(arr[bad[0]])}")
    return -1, np.ascontiguousarray(arr, dtype=np.int64)


def verify_conforming(result: Conforming, segments: ArrayLike) -> None:
    """Check every guarantee of a `conforming_delaunay` result exactly.

    The same check as ``verify=True``, on any result (for instance one read
    back from a stream): the triangles are the canonical (constrained)
    Delaunay triangulation of the points, each chain runs from its segment's
    first to its second endpoint through triangle edges, advancing strictly
    along the segment, each Steiner point lies on exactly its own chain
    within one grid cell of the segment, and no point lies in the region
    between a segment and its chain.

    Raises
    ------
    RuntimeError
        Naming the first guarantee that fails.

    Examples
    --------
    >>> segs = [[0, 1]]
    >>> r = conforming_delaunay([[0, 2], [10, 2], [5, 3], [5, 1]], segs)
    >>> verify_conforming(r, segs)
    >>> wrong = np.array([3], dtype=np.int32)  # there is no segment 3
    >>> verify_conforming(Conforming(r.points, r.triangles, r.chain_offsets, r.chain_nodes,
    ...                              wrong, r.constrained), segs)
    Traceback (most recent call last):
    ...
    RuntimeError: conforming verify: steiner_segment out of range
    """
    def ix(a, shape=(-1,)):
        return np.ascontiguousarray(np.asarray(a).reshape(shape), dtype=np.int32)

    pts = np.asarray(result.points)
    if pts.size and (pts.min() < 0 or pts.max() >= GRID_LIMIT):
        raise RuntimeError("conforming verify: points outside the grid")
    _core.verify_conforming(ix(pts, (-1, 2)), ix(result.triangles, (-1, 3)),
                            ix(result.chain_offsets), ix(result.chain_nodes),
                            ix(result.steiner_segment), ix(result.constrained),
                            ix(segments, (-1, 2)))


def node_segments(points: ArrayLike, segments: ArrayLike
                  ) -> tuple[NDArray[np.int64], NDArray[np.int32]]:
    """Node segments on the grid so that they only meet at common endpoints.

    Crossing and overlapping segments, T-junctions, points on segments,
    zero-length and duplicate segments are repaired by a snap-rounded overlay
    on the unit grid (GEOS via shapely, which must be installed): crossings
    become grid vertices, which can move the segments by up to half a cell
    and merge vertices closer than that.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` integer coordinates in ``[0, 2**30)``.
    segments : array_like
        ``(S, 2)`` point indices.

    Returns
    -------
    points : ndarray of int64, shape (N', 2)
        The distinct vertices of the noded graph, sorted (isolated input
        points that are on no segment are dropped).
    segments : ndarray of int32, shape (S', 2)
        Unique segments ``(i, j)``, ``i < j``, sorted; a valid input of
        `conforming_delaunay`.

    Examples
    --------
    >>> pts, seg = node_segments([[0, 0], [4, 4], [0, 4], [4, 0]], [[0, 1], [2, 3]])
    >>> pts.tolist()
    [[0, 0], [0, 4], [2, 2], [4, 0], [4, 4]]
    >>> seg.tolist()
    [[0, 2], [1, 2], [2, 3], [2, 4]]
    """
    try:
        import shapely
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("node_segments needs shapely (pip install shapely)") from e
    p = as_grid_points(points).astype(np.float64)
    s = np.asarray(segments)
    if s.size == 0:
        return np.empty((0, 2), dtype=np.int64), np.empty((0, 2), dtype=np.int32)
    s = _as_segments(s, len(p))
    lines = shapely.linestrings(p[s])
    noded = shapely.union_all(lines, grid_size=1)
    parts = shapely.get_parts(noded)
    parts = parts[shapely.get_type_id(parts) == 1]  # linestrings (points come from zero length)
    coords, index = shapely.get_coordinates(parts, return_index=True)
    coords = np.rint(coords).astype(np.int64)
    a = np.flatnonzero(index[1:] == index[:-1])
    out_pts, inv = np.unique(coords, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    seg = np.stack([inv[a], inv[a + 1]], axis=1)
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0).astype(np.int32)
    return out_pts, seg.reshape(-1, 2)
