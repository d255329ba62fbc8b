"""Node order for compression: walk the map edges so that consecutive nodes are neighbours.

The compact profile codes each node as a delta from the node before it, so the
stream order follows the boundaries: walk along map edges until stuck, then
jump to the unvisited node nearest to where the walk stopped, preferring one
next to a visited node (the other branch of a junction, which continues a
boundary) over the start of a new component (an island).  A depth-first walk
that backtracks to the last junction instead pays for long jumps: on the
real maps the nearest-first jumps made the node section 2-4% smaller.  The
walk only sets the order; the decoder never needs it.

The walk is compiled (``src/pmcdt/_core/order.cpp``: in Python it was half of
the encoder's time on the big maps); ``tests/reference_order.py`` is the plain
Python reference it is tested against.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import _core


def _pairs(a: NDArray[np.integer] | None, n: int, what: str) -> NDArray[np.int64]:
    a = np.empty((0, 2), np.int64) if a is None else np.asarray(a, dtype=np.int64).reshape(-1, 2)
    if len(a) and (a.min() < 0 or a.max() >= n):
        raise ValueError(f"{what}: node index outside [0, {n})")
    return np.ascontiguousarray(a)


def boundary_walk(points: NDArray[np.integer], edges: NDArray[np.integer],
                  prefer: NDArray[np.integer] | None = None) -> NDArray[np.int64]:
    """A permutation of the nodes that follows the graph of `edges`.

    Parameters
    ----------
    points : (n, 2) int
        Node coordinates (for the jumps: each goes to the nearest candidate,
        by exact squared distance, ties to the smaller index).
    edges : (E, 2) int
    prefer : (P, 2) int, optional
        Edges the walk takes first when it has a choice (the compact profile's
        constraints: one between consecutive nodes costs a fraction of a bit,
        between others about 20 bits, where a Delaunay edge costs its edge bit).

    Returns
    -------
    ndarray of int64
        ``order[k]`` is the node placed at stream position ``k``.  Nodes on no
        edge come last, in index order.

    Examples
    --------
    A square and a far triangle: the walk goes around each, then jumps once.

    >>> pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [9, 9], [10, 9], [9, 10]])
    >>> boundary_walk(pts, [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 4]]).tolist()
    [0, 1, 2, 3, 4, 5, 6]
    """
    points = np.ascontiguousarray(np.asarray(points, dtype=np.int64).reshape(-1, 2))
    n = len(points)
    return _core.boundary_walk(points, _pairs(edges, n, "edges"), _pairs(prefer, n, "prefer"))


def stream_order(points: NDArray[np.integer], n_original: int,
                 map_edges: NDArray[np.integer],
                 constraints: NDArray[np.integer] | None = None) -> NDArray[np.int64]:
    """Stream order of the compact profile: originals along the boundaries, Steiner points after.

    The map's own vertices (``0 <= v < n_original``) are walked as
    `boundary_walk` does, over the graph of their segments (each Steiner chain
    contracted into the segment it splits).  Each segment's Steiner points
    follow the later of its two endpoints, ordered from the earlier one; the
    segment between two consecutive originals goes first, since its Steiner
    points can then be coded by their position along it.  Where the walk has a
    choice it takes a `constraints` edge first (see `boundary_walk`): on
    counties-10m that cut the constraints between non-consecutive nodes from
    752 to 69 and the stream by 1 %.

    Examples
    --------
    A square with one Steiner point (4) on its edge 0-1: it follows node 1.

    >>> pts = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0]])
    >>> stream_order(pts, 4, [[0, 4], [4, 1], [1, 2], [2, 3], [3, 0]]).tolist()
    [0, 1, 4, 2, 3]
    """
    points = np.ascontiguousarray(np.asarray(points, dtype=np.int64).reshape(-1, 2))
    n = len(points)
    if not 0 <= n_original <= n:
        raise ValueError(f"n_original {n_original} outside [0, {n}]")
    return _core.stream_order(points, int(n_original), _pairs(map_edges, n, "map_edges"),
                              _pairs(constraints, n_original, "constraints"))
