"""Independent, exact reference checker for canonical Delaunay triangulations.

Written from the text of docs/design.md only: nothing here imports pmcdt,
and every geometric *decision* is taken on exact integers (Python ``int``, or
numpy ``int64`` where a comment proves the value cannot overflow).  Floats are
never used.

The checker is deliberately slow and simple; :func:`check_delaunay` accepts a
point set and a triangle list and either returns a small report or raises
:class:`TriangulationError` whose ``kind`` names the fault and whose message
names the offending triangles, edges or points.

Examples
--------
>>> pts = [(0, 0), (4, 0), (0, 4), (4, 4)]   # a square: four cocircular points
>>> check_delaunay(pts, [(0, 1, 2), (1, 3, 2)])["cocircular_edges"]
1
>>> check_delaunay(pts, [(0, 1, 3), (0, 3, 2)])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
reference.TriangulationError: [not_delaunay] edge (0, 3) between triangles 1 (0, 3, 2) and ...
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

Point = tuple[int, int]
Triangle = tuple[int, int, int]

#: Exclusive upper bound of a grid coordinate (docs/design.md).
GRID_LIMIT = 1 << 30

#: Quads whose coordinate spread is below this use the int64 in-circle path.
#: With every coordinate difference |d| < S: each lift dx^2 + dy^2 < 2 S^2, each
#: 2x2 minor < 2 S^2, so each of the three terms < 4 S^4 and the determinant
#: (and every partial sum) < 12 S^4.  For S = 2^14: 12 * 2^56 < 2^60 < 2^63.
_INT64_SPREAD = 1 << 14


class TriangulationError(AssertionError):
    """A triangle list is not the canonical Delaunay triangulation of its points.

    Attributes
    ----------
    kind : str
        Short machine-readable fault name: ``input``, ``index``,
        ``orientation``, ``unused_point``, ``overlap``, ``boundary``,
        ``area``, ``count``, ``collinear`` or ``not_delaunay``.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(f"[{kind}] {message}")
        self.kind = kind


# --------------------------------------------------------------------------
# Exact predicates (docs/design.md), pure Python integers.


def orient(a: Point, b: Point, c: Point) -> int:
    """Twice the signed area of (a, b, c): > 0 counter-clockwise, < 0 clockwise, 0 collinear.

    >>> orient((0, 0), (1, 0), (0, 1)), orient((0, 0), (0, 1), (1, 0))
    (1, -1)
    >>> orient((0, 0), (1, 1), (2, 2))
    0
    """
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def incircle_det(a: Point, b: Point, c: Point, d: Point) -> int:
    """The exact in-circle determinant; for counter-clockwise (a, b, c), > 0 when d is inside.

    ::

        | ax-dx  ay-dy  (ax-dx)^2 + (ay-dy)^2 |
        | bx-dx  by-dy  (bx-dx)^2 + (by-dy)^2 |
        | cx-dx  cy-dy  (cx-dx)^2 + (cy-dy)^2 |

    >>> incircle_det((0, 0), (2, 0), (0, 2), (1, 1)) > 0  # centre of the circle
    True
    >>> incircle_det((0, 0), (2, 0), (0, 2), (2, 2))      # cocircular
    0
    """
    adx, ady = a[0] - d[0], a[1] - d[1]
    bdx, bdy = b[0] - d[0], b[1] - d[1]
    cdx, cdy = c[0] - d[0], c[1] - d[1]
    return ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
            + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
            + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))


def perturbed_side(a: Point, b: Point, c: Point, d: Point) -> bool:
    """Decide a cocircular quad by the symbolic perturbation of docs/design.md.

    Takes the four points from the lexicographically largest down: the largest
    being `d` means outside; otherwise replace it by `d` in (a, b, c) and the sign
    of that orientation answers (positive: inside).  A zero orientation moves on
    to the next largest point.  Returns True for inside.
    """
    quad = {"a": a, "b": b, "c": c, "d": d}
    for name in sorted(quad, key=lambda k: quad[k], reverse=True):  # tuples sort by x, then y
        if name == "d":
            return False
        if name == "c":
            o = orient(a, b, d)
        elif name == "b":
            o = orient(a, d, c)
        else:
            o = orient(d, b, c)
        if o != 0:
            return o > 0
    return False  # unreachable for distinct points: some orientation is non-zero


def incircle_perturbed(a: Point, b: Point, c: Point, d: Point) -> bool:
    """The canonical in-circle test: is d inside the circumcircle of counter-clockwise (a, b, c)?

    >>> incircle_perturbed((0, 0), (2, 0), (0, 2), (2, 2))  # d = (2, 2) is the largest: outside
    False
    >>> incircle_perturbed((0, 0), (2, 2), (0, 2), (2, 0))  # b = (2, 2) is the largest
    True
    """
    det = incircle_det(a, b, c, d)
    if det != 0:
        return det > 0
    return perturbed_side(a, b, c, d)


# --------------------------------------------------------------------------
# Convex hull with collinear boundary points.


def hull_boundary(points: Sequence[Point]) -> list[int]:
    """Indices of every point on the convex hull's boundary, counter-clockwise.

    Collinear points on a hull side are included.  Andrew's monotone chain,
    popping only strict right turns; lexicographic order makes the vertical
    sides come out right.  Returns ``[]`` when all points are collinear (there is
    no 2D hull) or there are fewer than three.

    >>> hull_boundary([(0, 0), (2, 0), (1, 0), (1, 1), (0, 2), (2, 2), (0, 1)])
    [0, 2, 1, 5, 4, 6]
    """
    order = sorted(range(len(points)), key=lambda i: points[i])
    if len(order) < 3 or all(orient(points[order[0]], points[order[-1]], points[i]) == 0
                             for i in order):
        return []

    def chain(seq: Iterable[int]) -> list[int]:
        out: list[int] = []
        for i in seq:
            while len(out) >= 2 and orient(points[out[-2]], points[out[-1]], points[i]) < 0:
                out.pop()
            out.append(i)
        return out

    lower = chain(order)
    upper = chain(reversed(order))
    return lower[:-1] + upper[:-1]


def twice_polygon_area(points: Sequence[Point], ring: Sequence[int]) -> int:
    """Twice the signed area of the polygon ``ring`` (shoelace formula, exact)."""
    return sum(points[ring[i - 1]][0] * points[ring[i]][1] - points[ring[i]][0]
               * points[ring[i - 1]][1] for i in range(len(ring)))


# --------------------------------------------------------------------------
# Conversions.


def as_points(points: object) -> list[Point]:
    """Points as a list of ``(int, int)``; raises TriangulationError unless integer and distinct."""
    a = np.asarray(points)
    if a.size == 0:
        return []
    if a.ndim != 2 or a.shape[1] != 2:
        raise TriangulationError("input", f"points must be (N, 2), got shape {a.shape}")
    if a.dtype != object and not np.issubdtype(a.dtype, np.integer):
        raise TriangulationError("input", f"points must be integers, got dtype {a.dtype}")
    pts = [(int(x), int(y)) for x, y in a.tolist()]
    seen: dict[Point, int] = {}
    for i, p in enumerate(pts):
        if p in seen:
            raise TriangulationError("input", f"points {seen[p]} and {i} are both {p}")
        seen[p] = i
    return pts


def as_triangles(triangles: object) -> list[Triangle]:
    """Triangles as a list of ``(int, int, int)``."""
    t = np.asarray(triangles)
    if t.size == 0:
        return []
    if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
        raise TriangulationError("input", f"triangles must be (M, 3) integers, got shape "
                                          f"{t.shape} dtype {t.dtype}")
    return [(int(a), int(b), int(c)) for a, b, c in t.tolist()]


def canonical_triangle(t: Sequence[int]) -> Triangle:
    """Rotate a triangle so its smallest index comes first (orientation is kept)."""
    a, b, c = (int(v) for v in t)
    if a <= b and a <= c:
        return (a, b, c)
    if b <= a and b <= c:
        return (b, c, a)
    return (c, a, b)


def triangle_set(triangles: object, *, orientation: bool = True) -> frozenset[Triangle]:
    """The set of triangles up to rotation (or up to any permutation, ``orientation=False``)."""
    out = set()
    for t in as_triangles(triangles):
        out.add(canonical_triangle(t) if orientation else tuple(sorted(t)))
    return frozenset(out)


def edge_list(triangles: object) -> list[tuple[int, int]]:
    """Sorted unique undirected edges ``(from, to)``, ``from < to``, of a triangle list."""
    edges = set()
    for a, b, c in as_triangles(triangles):
        for u, v in ((a, b), (b, c), (c, a)):
            edges.add((min(u, v), max(u, v)))
    return sorted(edges)


# --------------------------------------------------------------------------
# Vectorised exact in-circle determinants (for the large checks).


def incircle_dets(P: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                  d: np.ndarray) -> list[int]:
    """Exact in-circle determinants of many quads (indices into the (N, 2) int array P).

    Quads with a coordinate spread below 2^14 are evaluated in int64 (the bound
    at `_INT64_SPREAD` proves that cannot overflow); the others as numpy object
    arrays of Python integers, which are exact at any size.
    """
    P = np.asarray(P, dtype=np.int64)
    out = np.empty(len(a), dtype=object)
    if len(a) == 0:
        return []
    # Differences of coordinates in [0, 2^30) are below 2^31: exact in int64.
    diffs = [P[v] - P[d] for v in (a, b, c)]
    spread = np.max(np.stack([np.abs(x).max(axis=1) for x in diffs]), axis=0)
    small = spread < _INT64_SPREAD
    for mask, dtype in ((small, np.int64), (~small, object)):
        if not mask.any():
            continue
        (adx, ady), (bdx, bdy), (cdx, cdy) = (
            (x[mask, 0].astype(dtype), x[mask, 1].astype(dtype)) for x in diffs)
        out[mask] = ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
                     + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
                     + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))
    return [int(v) for v in out]


# --------------------------------------------------------------------------
# The checker.


def _fmt(items: Iterable[object], limit: int = 5) -> str:
    items = list(items)
    s = ", ".join(str(x) for x in items[:limit])
    return s + (f" and {len(items) - limit} more" if len(items) > limit else "")


def check_triangulation(points: object, triangles: object) -> dict[str, int]:
    """Check that `triangles` is a triangulation of the convex hull of `points` using every point.

    Checks, in this order, each with its own ``kind`` on failure: indices in
    range (``index``); every triangle strictly counter-clockwise
    (``orientation``); every point a vertex (``unused_point``); no directed edge
    twice (``overlap``); the unmatched edges are exactly the convex hull's
    boundary edges, collinear hull points as vertices (``boundary``); the total
    area equals the hull's (``area``); ``2n - h - 2`` triangles (``count``).
    Fewer than three points or all collinear must give no triangles
    (``collinear``).

    Returns
    -------
    dict
        ``n``, ``h`` (points on the hull boundary), ``triangles``, ``interior_edges``.
    """
    pts = as_points(points)
    tris = as_triangles(triangles)
    n = len(pts)
    hull = hull_boundary(pts)
    if not hull:
        if tris:
            raise TriangulationError("collinear", f"{n} points with no 2D hull (fewer than 3 or "
                                                  f"all collinear) but {len(tris)} triangles")
        return {"n": n, "h": 0, "triangles": 0, "interior_edges": 0}

    bad = [i for i, t in enumerate(tris) if not all(0 <= v < n for v in t)]
    if bad:
        raise TriangulationError("index", f"triangles {_fmt(f'{i} {tris[i]}' for i in bad)} "
                                          f"have a vertex index outside [0, {n})")
    for i, (a, b, c) in enumerate(tris):
        o = orient(pts[a], pts[b], pts[c])
        if o <= 0:
            what = "degenerate (zero area)" if o == 0 else f"clockwise (orient = {o})"
            raise TriangulationError("orientation", f"triangle {i} {tris[i]} = "
                                     f"{pts[a]}, {pts[b]}, {pts[c]} is {what}")
    used = [False] * n
    for t in tris:
        for v in t:
            used[v] = True
    unused = [i for i in range(n) if not used[i]]
    if unused:
        raise TriangulationError("unused_point", f"points {_fmt(f'{i} {pts[i]}' for i in unused)}"
                                                 f" are not vertices of any triangle")

    # Directed edge (u, v) -> (triangle, opposite vertex).  With every triangle
    # counter-clockwise, an edge used twice the same way means two triangles on
    # the same side of it: they overlap.
    half: dict[tuple[int, int], tuple[int, int]] = {}
    for i, (a, b, c) in enumerate(tris):
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            if (u, v) in half:
                j = half[(u, v)][0]
                raise TriangulationError("overlap", f"edge ({u}, {v}) runs the same way in "
                                         f"triangles {j} {tris[j]} and {i} {tris[i]}")
            half[(u, v)] = (i, w)

    boundary = {e for e in half if (e[1], e[0]) not in half}
    hull_edges = {(hull[k - 1], hull[k]) for k in range(len(hull))}
    if boundary != hull_edges:
        extra = sorted(boundary - hull_edges)
        missing = sorted(hull_edges - boundary)
        msg = []
        if extra:
            msg.append(f"unmatched edges not on the hull boundary (a hole, a gap or a missing "
                       f"triangle): {_fmt(f'{e} of triangle {half[e][0]}' for e in extra)}")
        if missing:
            msg.append(f"hull edges not on the triangles' boundary: {_fmt(missing)}")
        raise TriangulationError("boundary", "; ".join(msg))

    area = sum(orient(pts[a], pts[b], pts[c]) for a, b, c in tris)
    hull_area = twice_polygon_area(pts, hull)
    if area != hull_area:
        raise TriangulationError("area", f"twice the triangles' area is {area}, twice the "
                                         f"hull's {hull_area}")
    h = len(hull)
    if len(tris) != 2 * n - h - 2:
        raise TriangulationError("count", f"{len(tris)} triangles, 2n - h - 2 = "
                                          f"{2 * n - h - 2} (n = {n}, h = {h})")
    return {"n": n, "h": h, "triangles": len(tris),
            "interior_edges": (3 * len(tris) - h) // 2}


def check_delaunay(points: object, triangles: object) -> dict[str, int]:
    """Check that `triangles` is *the* canonical Delaunay triangulation of `points`.

    Runs :func:`check_triangulation`, then tests every interior edge (a, b)
    with triangles (a, b, c) and (b, a, d): it is locally Delaunay when
    ``incircle_perturbed(a, b, c, d)`` is False.  The test is also evaluated
    from the other side, ``incircle_perturbed(b, a, d, c)``, which the lifting
    argument says must agree; a disagreement is reported too (it would mean
    the perturbation is not a consistent lifting).  Local Delaunayhood of every
    edge under a consistent perturbation characterises the unique canonical
    triangulation, so passing this check is passing the spec.

    Returns
    -------
    dict
        The report of :func:`check_triangulation` plus ``cocircular_edges``,
        the number of interior edges whose quad is exactly cocircular (decided
        by the perturbation alone).
    """
    report = check_triangulation(points, triangles)
    report["cocircular_edges"] = 0
    if report["triangles"] == 0:
        return report
    pts = as_points(points)
    tris = as_triangles(triangles)
    quads = []  # (a, b, c, d, triangle of c, triangle of d)
    half = {}
    for i, (a, b, c) in enumerate(tris):
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            half[(u, v)] = (i, w)
    for (u, v), (i, w) in half.items():
        if u < v and (v, u) in half:
            j, x = half[(v, u)]
            quads.append((u, v, w, x, i, j))
    cols = np.array([q[:4] for q in quads], dtype=np.int64).reshape(-1, 4).T
    dets = incircle_dets(np.array(pts, dtype=np.int64), *cols)
    for (a, b, c, d, i, j), det in zip(quads, dets, strict=True):
        if det == 0:
            report["cocircular_edges"] += 1
            inside = perturbed_side(pts[a], pts[b], pts[c], pts[d])
            other = perturbed_side(pts[b], pts[a], pts[d], pts[c])
            if inside != other:
                raise TriangulationError("not_delaunay", f"perturbation disagrees with itself "
                                         f"on edge ({a}, {b}): {pts[a]}, {pts[b]}, {pts[c]}, "
                                         f"{pts[d]}")
        else:
            inside = det > 0
        if inside:
            how = "cocircular, perturbation says inside" if det == 0 else f"det = {det}"
            raise TriangulationError(
                "not_delaunay",
                f"edge ({a}, {b}) between triangles {i} {tris[i]} and {j} {tris[j]} is not "
                f"locally Delaunay: point {d} {pts[d]} is inside the circumcircle of "
                f"{pts[a]}, {pts[b]}, {pts[c]} ({how})")
    return report
