"""Canonical constrained Delaunay triangulation: the decoder side of the hybrid.

Where conforming a map edge would cost more than naming it, the stream sends
the edge explicitly and both sides triangulate with the canonical
*constrained* Delaunay triangulation (docs/design.md).  Like
`pmcdt.delaunay`, it is defined mathematically, so every correct
implementation produces the same triangles, and every decision is an exact
integer predicate.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .geometry import as_grid_points, as_index_pairs

__all__ = ["DelaunayMesh", "constrained_delaunay", "constrained_delaunay_edges"]


def constrained_delaunay(points: ArrayLike, constraints: ArrayLike) -> NDArray[np.int32]:
    """Canonical constrained Delaunay triangulation of grid points with constraint edges.

    Definition: the unique triangulation of the convex hull of the points,
    using every point, containing every constraint as an edge, in which every
    non-constraint edge is locally Delaunay under the canonical perturbed
    in-circle test of docs/design.md (exact in-circle determinant,
    cocircular ties broken by the lexicographic symbolic perturbation).  With
    no constraints, or constraints that are already Delaunay edges, it is
    `pmcdt.delaunay`.  It depends only on the geometry, never on the order of
    the points or of the constraints (beyond relabelling).  No decision depends
    on floating-point rounding.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` distinct integer coordinates in ``[0, 2**30)``.
    constraints : array_like
        ``(S, 2)`` indices into `points`: the edges the triangulation must
        contain.  They must not cross each other nor pass through a point.

    Returns
    -------
    ndarray of int32, shape (M, 3)
        Triangles as indices into `points` in the convention of
        `pmcdt.delaunay`, ``M = 2N - h - 2`` with ``h`` the number of points on the hull; empty
        when fewer than three points or all are collinear (and there are no
        constraints: with constraints that is an error).

    Raises
    ------
    ValueError
        For invalid coordinates or duplicate points (as `pmcdt.delaunay`); for
        constraints with a bad shape, an index out of range, zero length or a
        duplicate (the rows are named); for two constraints that cross (both
        named) or a constraint passing through a point (both named); for
        constraints on points that are all collinear (no triangulation).

    See Also
    --------
    pmcdt.delaunay : the unconstrained canonical triangulation.
    constrained_delaunay_edges : its edges, with the constraint flag.

    Examples
    --------
    The Delaunay triangulation of this quadrilateral uses the diagonal 1-3; a
    constraint forces the other one:

    >>> pts = [[0, 0], [4, 1], [5, 5], [1, 4]]
    >>> from pmcdt import delaunay
    >>> delaunay(pts).tolist()
    [[0, 1, 3], [1, 2, 3]]
    >>> constrained_delaunay(pts, [[0, 2]]).tolist()
    [[0, 1, 2], [0, 2, 3]]
    >>> constrained_delaunay(pts, [[0, 2], [1, 3]])
    Traceback (most recent call last):
    ...
    ValueError: constraints 0 (joining points 0 and 2) and 1 (joining points 1 and 3) cross

    No constraints is `pmcdt.delaunay`; constraints on collinear points have no
    triangulation to hold them:

    >>> constrained_delaunay(pts, []).tolist()
    [[0, 1, 3], [1, 2, 3]]
    >>> constrained_delaunay([[0, 0], [1, 1], [2, 2]], [[0, 1]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: the points are all collinear (or fewer than 3): there is no triangulation ...
    """
    return _constrained_mesh(points, constraints).triangles


def _no_triangles_for(c: NDArray, n_triangles: int) -> None:
    # Collinear points (or fewer than three) have no triangulation: the constraints would be
    # lost silently.
    if n_triangles == 0 and len(c):
        raise ValueError(f"the points are all collinear (or fewer than 3): there is no "
                         f"triangulation to hold the {len(c)} constraints")


def constrained_delaunay_edges(
        points: ArrayLike, constraints: ArrayLike) -> tuple[NDArray[np.int32], NDArray[np.bool_]]:
    """Edges of the canonical constrained Delaunay triangulation, and which are constraints.

    Parameters
    ----------
    points, constraints : array_like
        As for `constrained_delaunay`.

    Returns
    -------
    edges : ndarray of int32, shape (E, 2)
        ``(from, to)`` with ``from < to``, sorted by ``(from, to)``: the order
        of `pmcdt.delaunay_edges` and of the stream's edge bits.
    is_constraint : ndarray of bool, shape (E,)
        True for the edges that are constraints (exactly ``S`` of them).

    Examples
    --------
    >>> edges, is_constraint = constrained_delaunay_edges(
    ...     [[0, 0], [4, 1], [5, 5], [1, 4]], [[2, 0]])
    >>> edges.tolist()
    [[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]
    >>> is_constraint.tolist()
    [False, True, False, False, False]
    """
    return _constrained_mesh(points, constraints).edges()


def _constrained_mesh(points: ArrayLike, constraints: ArrayLike) -> DelaunayMesh:
    mesh = DelaunayMesh(points)
    mesh.constrain(constraints)
    return mesh


class DelaunayMesh:
    """The canonical Delaunay triangulation of grid points, into which constraints go later.

    ``DelaunayMesh(p)`` then ``.constrain(c)`` gives the triangles of
    ``constrained_delaunay(p, c)``, building the Delaunay triangulation once: a
    decoder needs its edges first (the compact profile codes constraints against
    them), then puts the constraints into the same mesh.

    Parameters
    ----------
    points : array_like
        ``(N, 2)`` distinct integer coordinates in ``[0, 2**30)``.

    Raises
    ------
    ValueError
        As `pmcdt.delaunay`; `constrain` as `constrained_delaunay`.

    Examples
    --------
    >>> m = DelaunayMesh([[0, 0], [4, 1], [5, 5], [1, 4]])
    >>> m.triangles.tolist()
    [[0, 1, 3], [1, 2, 3]]
    >>> m.constrain([[0, 2]])
    >>> m.triangles.tolist()
    [[0, 1, 2], [0, 2, 3]]
    >>> edges, is_constraint = m.edges()
    >>> edges[is_constraint].tolist()
    [[0, 2]]
    >>> m.halfedges.tolist()  # the diagonal: half-edge 2 (2 -> 0) and 3 (0 -> 2)
    [-1, -1, 3, 2, -1, -1]
    """

    def __init__(self, points: ArrayLike):
        self._points = as_grid_points(points)
        self._mesh = _core.DelaunayMesh(self._points)
        self._constrained = False

    @property
    def triangles(self) -> NDArray[np.int32]:
        """Triangles ``(M, 3)``: those of `pmcdt.delaunay` (before `constrain`) or of
        `constrained_delaunay` (after)."""
        return self._mesh.triangles()

    def edges(self) -> tuple[NDArray[np.int32], NDArray[np.bool_]]:
        """Edges ``(E, 2)`` sorted by ``(from, to)`` with ``from < to``, and per edge whether it
        is a constraint (as `constrained_delaunay_edges`)."""
        return self._mesh.edges()

    @property
    def halfedges(self) -> NDArray[np.int32]:
        """Per half-edge ``3 t + i`` of `triangles` (from vertex ``i`` of triangle ``t`` to the
        next one), its twin in the neighbouring triangle, or -1 on the hull."""
        return self._mesh.halfedges()

    def constrain(self, constraints: ArrayLike) -> None:
        """Insert constraint edges (once: a second call would change the definition)."""
        if self._constrained:
            raise RuntimeError("DelaunayMesh.constrain: the mesh is already constrained")
        # Shape, dtype and range here; zero length, duplicates and crossings in the core.
        c = as_index_pairs(constraints, len(self._points), "constraints")
        n_triangles = self._mesh.constrain(c)
        self._constrained = True
        _no_triangles_for(c, n_triangles)
