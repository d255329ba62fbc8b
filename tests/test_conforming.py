"""Conforming Delaunay triangulation: the guarantees, checked independently of the core.

`check_conforming` re-derives every promise of `pmcdt.conforming_delaunay` with
exact integer numpy arithmetic (and CGAL's Delaunay_triangulation_2, or the
pure-Python reference checker, for the triangles): the input points come
first and unchanged, the triangles are the canonical Delaunay triangulation
of all points, every chain runs between its segment's endpoints through
triangle edges, advancing strictly along the segment, every Steiner point is
within one grid cell of its segment, and no vertex lies in the closed polygon
between a segment and its chain.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pslg import REAL_MAPS, SYNTHETIC_MAPS, map_graph
from reference import check_delaunay, check_triangulation, incircle_perturbed, triangle_set
from strategies import examples

import pmcdt

shapely = pytest.importorskip("shapely")
cKDTree = pytest.importorskip("scipy.spatial").cKDTree

# --------------------------------------------------------------------------
# independent checker


def cgal_triangles(points: np.ndarray) -> list[tuple[int, int, int]]:
    """CGAL's Delaunay triangles of the points, as index triples."""
    from CGAL.CGAL_Kernel import Point_2
    from CGAL.CGAL_Triangulation_2 import Delaunay_triangulation_2

    dt = Delaunay_triangulation_2()
    dt.insert([Point_2(float(x), float(y)) for x, y in points.tolist()])
    assert dt.number_of_vertices() == len(points)
    index = {(int(x), int(y)): i for i, (x, y) in enumerate(points.tolist())}
    out = []
    for f in dt.finite_faces():
        out.append(tuple(index[(int(f.vertex(k).point().x()), int(f.vertex(k).point().y()))]
                         for k in range(3)))
    return out


def edge_keys(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
    return (lo << 32) | hi


def isqrt(v: np.ndarray) -> np.ndarray:
    """Exact floor(sqrt(v)) of int64 values below 2^62."""
    r = np.floor(np.sqrt(v.astype(np.float64))).astype(np.int64)
    r -= (r * r > v)
    r += ((r + 1) * (r + 1) <= v)
    return r


def in_closed_polygon(poly: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Exact: which points of w (k, 2) are inside or on the boundary of the closed
    polygon (m, 2) (any orientation, self-touching allowed: nonzero winding)."""
    p = poly[:, None, :]
    q = np.roll(poly, -1, axis=0)[:, None, :]
    W = w[None, :, :]
    o = (q[..., 0] - p[..., 0]) * (W[..., 1] - p[..., 1]) - \
        (q[..., 1] - p[..., 1]) * (W[..., 0] - p[..., 0])
    on_edge = ((o == 0)
               & (np.minimum(p[..., 0], q[..., 0]) <= W[..., 0])
               & (W[..., 0] <= np.maximum(p[..., 0], q[..., 0]))
               & (np.minimum(p[..., 1], q[..., 1]) <= W[..., 1])
               & (W[..., 1] <= np.maximum(p[..., 1], q[..., 1])))
    up = (p[..., 1] <= W[..., 1]) & (q[..., 1] > W[..., 1]) & (o > 0)
    down = (p[..., 1] > W[..., 1]) & (q[..., 1] <= W[..., 1]) & (o < 0)
    wind = up.sum(axis=0) - down.sum(axis=0)
    return on_edge.any(axis=0) | (wind != 0)


def check_conforming(points, segments, r: pmcdt.Conforming, reference: str = "exact") -> None:
    points = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    segments = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    N, S = len(points), len(segments)
    P = r.points
    assert P.dtype == np.int64 and P.ndim == 2 and P.shape[1] == 2
    assert np.array_equal(P[:N], points), "input points must come first, unchanged"
    K = len(P) - N
    assert r.steiner_segment.shape == (K,)
    assert len(np.unique(P, axis=0)) == len(P), "points must be distinct"
    off, nodes = np.asarray(r.chain_offsets), np.asarray(r.chain_nodes, dtype=np.int64)

    # The triangles: the canonical Delaunay triangulation of all points, or
    # with constrained segments the canonical constrained one.
    ours = triangle_set(r.triangles)
    if r.constrained.size:
        cons = np.asarray(r.constrained)
        assert np.all(np.diff(cons) > 0) and cons[0] >= 0 and cons[-1] < S
        pieces = np.concatenate([np.c_[nodes[off[s]:off[s + 1] - 1], nodes[off[s] + 1:off[s + 1]]]
                                 for s in cons.tolist()])
        assert ours == triangle_set(pmcdt.constrained_delaunay(P, pieces))
        check_triangulation(P, r.triangles)
        check_locally_delaunay(P, r.triangles, pieces)
    elif reference == "cgal":
        assert ours == triangle_set(cgal_triangles(P))
    else:
        check_delaunay(P, r.triangles)  # exact pure-Python checker: raises on failure
        assert ours == triangle_set(pmcdt.delaunay(P))

    # Chains: CSR layout, endpoints, Steiner points each on exactly its own chain.
    assert off.shape == (S + 1,) and off[0] == 0 and off[-1] == len(nodes)
    assert np.all(np.diff(off) >= 2)
    assert np.array_equal(nodes[off[:-1]], segments[:, 0])
    assert np.array_equal(nodes[off[1:] - 1], segments[:, 1])
    sid = np.repeat(np.arange(S), np.diff(off))
    interior = np.ones(len(nodes), dtype=bool)
    interior[off[:-1]] = False
    interior[off[1:] - 1] = False
    inner = nodes[interior]
    assert np.all(inner >= N), "only Steiner points inside a chain"
    assert np.array_equal(np.sort(inner), np.arange(N, N + K)), "each Steiner point on one chain"
    assert np.array_equal(r.steiner_segment[inner - N], sid[interior])

    # Consecutive chain nodes are triangle edges.
    same = sid[1:] == sid[:-1]
    u, v = nodes[:-1][same], nodes[1:][same]
    t = np.asarray(r.triangles, dtype=np.int64)
    tri_keys = np.unique(edge_keys(t.ravel(), np.roll(t, -1, axis=1).ravel()))
    missing = ~np.isin(edge_keys(u, v), tri_keys)
    assert not missing.any(), f"chain edges not in the triangulation: {np.c_[u, v][missing][:5]}"

    # Advancing strictly along the segment, Steiner points within one cell of it.
    a, b = P[segments[sid, 0]], P[segments[sid, 1]]
    d = b - a
    w = P[nodes]
    D = ((w - a) * d).sum(axis=1)
    H = d[:, 0] * (w[:, 1] - a[:, 1]) - d[:, 1] * (w[:, 0] - a[:, 0])
    L2 = (d * d).sum(axis=1)
    assert np.all(D[1:][same] > D[:-1][same]), "chain does not advance along its segment"
    far = interior & (np.abs(H) > isqrt(L2))  # |H| / |ab| > 1 cell
    assert not far.any(), f"Steiner points farther than one cell: {nodes[far][:5]}"

    # No vertex in the closed region between a segment and its chain.
    counts = np.diff(off)
    bent = np.flatnonzero(counts > 2)
    if len(bent):
        tree = cKDTree(P)
        for s in bent.tolist():
            chain = nodes[off[s]:off[s + 1]]
            A, B = P[segments[s, 0]], P[segments[s, 1]]
            mid = (A + B) / 2
            radius = math.hypot(*(B - A)) / 2 + 2
            cand = np.asarray(tree.query_ball_point(mid, radius), dtype=np.int64)
            cand = np.setdiff1d(cand, chain)
            if len(cand):
                inside = in_closed_polygon(P[chain], P[cand])
                assert not inside.any(), (
                    f"points {cand[inside][:5]} lie between segment {s} and its chain")


def check_locally_delaunay(P: np.ndarray, triangles, constraints: np.ndarray) -> None:
    """Every edge shared by two triangles and not a constraint passes the exact
    canonical in-circle test (pure Python, reference.incircle_perturbed)."""
    fixed = {tuple(sorted(e)) for e in np.asarray(constraints).tolist()}
    apex: dict[tuple[int, int], int] = {}
    pts = [tuple(p) for p in P.tolist()]
    for a, b, c in np.asarray(triangles).tolist():
        for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
            apex[(x, y)] = z
    for (x, y), z in apex.items():
        w = apex.get((y, x))
        if w is None or x > y or (x, y) in fixed:
            continue
        assert not incircle_perturbed(pts[x], pts[y], pts[z], pts[w]), (
            f"edge {x}-{y} is neither a constraint nor locally Delaunay")


def conform_and_check(points, segments, reference="exact", **kw) -> pmcdt.Conforming:
    r = pmcdt.conforming_delaunay(points, segments, verify=True, **kw)
    check_conforming(points, segments, r, reference)
    return r


# --------------------------------------------------------------------------
# the checker itself can fail


def test_checker_catches_a_point_between_segment_and_chain():
    poly = np.array([[0, 0], [5, 1], [10, 0]])
    assert in_closed_polygon(poly, np.array([[5, 0], [4, 0], [5, 1]])).tolist() == [True] * 3
    assert not in_closed_polygon(poly, np.array([[5, 2], [5, -1], [11, 0]])).any()


def test_checker_catches_broken_results():
    pts = [[0, 2], [10, 2], [5, 3], [5, 1]]
    r = conform_and_check(pts, [[0, 1]])
    assert r.n_steiner == 1
    bad = pmcdt.Conforming(r.points, r.triangles, r.chain_offsets,
                           np.array([0, 1], dtype=np.int32), r.steiner_segment[:0],
                           r.constrained)
    with pytest.raises(AssertionError):
        check_conforming(pts, [[0, 1]], bad)
    moved = r.points.copy()
    moved[4] = [5, 0]  # two cells away from the segment (and not Delaunay any more)
    bad = pmcdt.Conforming(moved, r.triangles, r.chain_offsets, r.chain_nodes,
                           r.steiner_segment, r.constrained)
    with pytest.raises(AssertionError):
        check_conforming(pts, [[0, 1]], bad)


def test_core_verify_catches_broken_results():
    segs = [[0, 1]]
    pts = [[0, 2], [10, 2], [5, 3], [5, 1]]
    r = pmcdt.conforming_delaunay(pts, segs)
    pmcdt.verify_conforming(r, segs)

    def broken(**kw):
        fields = dict(points=r.points, triangles=r.triangles, chain_offsets=r.chain_offsets,
                      chain_nodes=r.chain_nodes, steiner_segment=r.steiner_segment,
                      constrained=r.constrained)
        fields.update(kw)
        with pytest.raises(RuntimeError, match="conforming verify"):
            pmcdt.verify_conforming(pmcdt.Conforming(**fields), segs)

    broken(chain_nodes=np.array([0, 1, 4], dtype=np.int32))   # wrong endpoints
    broken(chain_nodes=np.array([0, 1], dtype=np.int32),
           chain_offsets=np.array([0, 2]))                     # Steiner point on no chain
    broken(triangles=r.triangles[:-1])                         # not the triangulation
    broken(steiner_segment=np.array([3], dtype=np.int32))      # no such segment
    # A constraint the triangles do not have (the Delaunay ones lack 0-1).
    broken(points=r.points[:4], triangles=pmcdt.delaunay(pts),
           chain_nodes=np.array([0, 1], dtype=np.int32), chain_offsets=np.array([0, 2]),
           steiner_segment=np.empty(0, dtype=np.int32), constrained=np.array([0], dtype=np.int32))
    moved = r.points.copy()
    moved[4] = [5, 0]
    broken(points=moved)
    # A point between the segment and its chain: the chain (0, 4, 1) bent through
    # (5, 3) with (5, 2) below it, all Delaunay edges.
    pts2 = np.array([[0, 2], [10, 2], [5, 2], [5, 0]])
    r2 = pmcdt.Conforming(np.vstack([pts2, [[5, 3]]]).astype(np.int64),
                          pmcdt.delaunay(np.vstack([pts2, [[5, 3]]])),
                          np.array([0, 3]), np.array([0, 4, 1], dtype=np.int32),
                          np.array([0], dtype=np.int32), np.empty(0, dtype=np.int32))
    with pytest.raises(RuntimeError, match=r"point 2 \(5, 2\) lies between segment 0 and its"):
        pmcdt.verify_conforming(r2, [[0, 1]])


# --------------------------------------------------------------------------
# small exact cases


def test_already_delaunay_needs_nothing():
    pts = [[0, 0], [10, 0], [10, 10], [0, 10]]
    r = conform_and_check(pts, [[0, 1], [1, 2], [2, 3], [3, 0]])
    assert r.n_steiner == 0
    assert r.chain(2).tolist() == [2, 3]


def test_missing_diagonal_is_split_on_the_grid():
    pts = [[0, 2], [10, 2], [5, 3], [5, 1]]
    r = conform_and_check(pts, [[0, 1]])
    assert r.points[4:].tolist() == [[5, 2]]
    assert r.chain(0).tolist() == [0, 4, 1]
    assert r.steiner_segment.tolist() == [0]


def test_long_segment_through_a_point_cloud():
    rng = np.random.default_rng(5)
    pts = np.unique(rng.integers(0, 1000, size=(400, 2)), axis=0)
    pts = pts[np.abs(pts[:, 1] - 500) > 3]  # keep the segment's neighbourhood clear
    pts = np.vstack([pts, [[0, 500], [999, 500]]])
    n = len(pts)
    r = conform_and_check(pts, [[n - 2, n - 1]])
    assert r.n_steiner > 0
    assert r.chain(0)[0] == n - 2 and r.chain(0)[-1] == n - 1


# --------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("segments, message", [
    ([[0, 5]], r"outside \[0, 4\) at segments 0"),
    ([[0, -1]], r"outside \[0, 4\)"),
    ([[1, 1]], r"segment 0 \(joining points 1 and 1\) has zero length"),
    ([[0, 1], [1, 0]], r"segments 0 and 1 are duplicates"),
    ([[0, 2], [1, 3]], r"segments 0 and 1 cross"),
])
def test_invalid_segments_are_named(segments, message):
    pts = [[0, 0], [4, 0], [4, 4], [0, 4]]
    with pytest.raises(ValueError, match=message):
        pmcdt.conforming_delaunay(pts, segments)


def test_point_on_segment_interior_is_named():
    pts = [[0, 0], [4, 0], [2, 0], [2, 3]]
    with pytest.raises(ValueError, match=r"point 2 \(2, 0\) lies on the interior of segment 0"):
        pmcdt.conforming_delaunay(pts, [[0, 1], [2, 3]])


def test_overlap_is_named():
    # A collinear overlap always puts an endpoint on the other segment's interior.
    pts = [[0, 0], [4, 0], [2, 0], [6, 0], [0, 5]]
    either = (r"point 1 \(4, 0\) lies on the interior of segment 1"
              r"|point 2 \(2, 0\) lies on the interior of segment 0")
    with pytest.raises(ValueError, match=either):
        pmcdt.conforming_delaunay(pts, [[0, 1], [2, 3]])
    with pytest.raises(ValueError, match=either):
        pmcdt.validate_segments(pts, [[0, 1], [2, 3]])
    with pytest.raises(ValueError, match=r"point 1 \(4, 0\) lies on the interior of segment 1"):
        pmcdt.validate_segments([[0, 0], [4, 0], [8, 0], [0, 5]], [[0, 1], [0, 2]])


def test_duplicate_points_and_bad_shapes():
    with pytest.raises(ValueError, match="duplicate points: 0 and 2"):
        pmcdt.conforming_delaunay([[0, 0], [4, 0], [0, 0], [0, 4]], [[0, 1]])
    with pytest.raises(ValueError, match=r"expected an \(S, 2\) array"):
        pmcdt.conforming_delaunay([[0, 0], [4, 0], [0, 4]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="integer point indices"):
        pmcdt.conforming_delaunay([[0, 0], [4, 0], [0, 4]], [[0.0, 1.0]])
    with pytest.raises(ValueError, match="collinear"):
        pmcdt.conforming_delaunay([[0, 0], [4, 0], [8, 0]], [[0, 1]])


def test_budget_zero_keeps_the_missing_segment_as_a_constraint():
    pts = [[0, 2], [10, 2], [5, 3], [5, 1]]
    r = conform_and_check(pts, [[0, 1]], budget=0)
    assert r.constrained.tolist() == [0] and r.n_steiner == 0
    assert r.chain(0).tolist() == [0, 1]
    # The constraint replaces the Delaunay diagonal (5, 1)-(5, 3).
    assert triangle_set(r.triangles) == triangle_set([[0, 3, 1], [0, 1, 2]])
    r = conform_and_check(pts, [[0, 1]], budget=1)
    assert r.constrained.size == 0 and r.n_steiner == 1


def test_bad_budget():
    with pytest.raises(ValueError, match="budget"):
        pmcdt.conforming_delaunay([[0, 0], [4, 0], [0, 4]], [[0, 1]], budget=-1)


def test_validation_of_many_crossings_names_a_pair():
    rng = np.random.default_rng(1)
    pts = rng.permutation(np.unique(rng.integers(0, 10_000, size=(2000, 2)), axis=0))
    seg = np.arange(len(pts) // 2 * 2).reshape(-1, 2)
    with pytest.raises(ValueError, match=r"segments \d+ and \d+ cross|lies on the interior"):
        pmcdt.validate_segments(pts, seg)


def _conflict(P, s, t) -> bool:
    """Brute force: do segments s and t meet anywhere but at a common endpoint?"""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on(a, b, p):  # p on the closed segment ab
        return (orient(a, b, p) == 0 and min(a[0], b[0]) <= p[0] <= max(a[0], b[0])
                and min(a[1], b[1]) <= p[1] <= max(a[1], b[1]))

    a, b, c, d = (tuple(P[i]) for i in (*s, *t))
    shared = {s[0], s[1]} & {t[0], t[1]}
    if shared:
        x = shared.pop()
        o1 = t[0] if t[1] == x else t[1]
        o0 = s[0] if s[1] == x else s[1]
        return on(a, b, tuple(P[o1])) or on(c, d, tuple(P[o0]))
    o = [orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)]
    if o[0] * o[1] < 0 and o[2] * o[3] < 0:
        return True
    return on(a, b, c) or on(a, b, d) or on(c, d, a) or on(c, d, b)


@settings(max_examples=examples(150))
@given(st.integers(0, 2**32 - 1), st.integers(2, 30), st.integers(5, 200))
def test_validation_agrees_with_brute_force(seed, n_seg, extent):
    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, extent, size=(2 * n_seg, 2)), axis=0)
    if len(pts) < 2:
        return
    seg = rng.integers(0, len(pts), size=(n_seg, 2))
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0)
    P = pts.tolist()
    bad = any(_conflict(P, seg[i].tolist(), seg[j].tolist())
              for i in range(len(seg)) for j in range(i + 1, len(seg)))
    # Points on a segment's interior that are no endpoint of a segment count too.
    used = set(seg.ravel().tolist())
    for i in range(len(P)):
        if i in used:
            continue
        for a, b in seg.tolist():
            x, y = P[i]
            (ax, ay), (bx, by) = P[a], P[b]
            if ((bx - ax) * (y - ay) - (by - ay) * (x - ax) == 0
                    and min(ax, bx) <= x <= max(ax, bx) and min(ay, by) <= y <= max(ay, by)):
                bad = True
    # validate_segments (bucket grid) and conforming_delaunay (walks through the
    # Delaunay triangulation) find conflicts by different means.
    if bad:
        with pytest.raises(ValueError):
            pmcdt.validate_segments(pts, seg)
        with pytest.raises(ValueError, match="cross|interior|overlap|collinear"):
            pmcdt.conforming_delaunay(pts, seg, budget=0)
    else:
        pmcdt.validate_segments(pts, seg)
        try:
            pmcdt.conforming_delaunay(pts, seg, budget=0)
        except ValueError as e:
            assert "collinear" in str(e)


# --------------------------------------------------------------------------
# noding


def test_node_segments_repairs_crossings_and_overlaps():
    pts = [[0, 0], [10, 10], [0, 10], [10, 0], [2, 5], [12, 5], [5, 5], [0, 3], [0, 7]]
    seg = [[0, 1], [2, 3], [4, 5], [4, 6], [7, 8], [7, 8]]
    with pytest.raises(ValueError):
        pmcdt.validate_segments(pts, seg)
    p2, s2 = pmcdt.node_segments(pts, seg)
    pmcdt.validate_segments(p2, s2)
    assert [5, 5] in p2.tolist()
    conform_and_check(p2, s2)


# --------------------------------------------------------------------------
# hypothesis planar graphs

coord = st.integers(0, 60)


@st.composite
def random_noded(draw):
    segs = draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=1, max_size=12))
    pts = np.array([p for x0, y0, x1, y1 in segs for p in ((x0, y0), (x1, y1))])
    idx = np.arange(len(pts)).reshape(-1, 2)
    return pts, idx


@st.composite
def squares(draw):
    nx, ny = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    # Spacing above the jitter: on a unit lattice full of vertices a diagonal
    # can be impossible to conform (no free grid point), which is no bug.
    sx, sy = draw(st.integers(4, 30)), draw(st.integers(4, 30))
    jitter = draw(st.integers(0, 2))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    gx, gy = np.meshgrid(np.arange(nx + 1) * sx, np.arange(ny + 1) * sy, indexing="ij")
    n = (nx + 1) * (ny + 1)
    pts = np.c_[gx.ravel(), gy.ravel()] + 4 + rng.integers(0, jitter + 1, size=(n, 2))
    ids = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    seg = [(ids[i, j], ids[i + 1, j]) for i in range(nx) for j in range(ny + 1)]
    seg += [(ids[i, j], ids[i, j + 1]) for i in range(nx + 1) for j in range(ny)]
    return pts, np.array(seg)


@st.composite
def fans(draw):
    """Thin wedges: rays from one apex to nearly collinear far points, plus their rim."""
    m = draw(st.integers(2, 8))
    R = draw(st.integers(20, 3000))
    steps = draw(st.lists(st.integers(1, 6), min_size=m - 1, max_size=m - 1))
    ys = np.concatenate([[0], np.cumsum(steps)]) + 10
    pts = np.vstack([[[10, 10 + int(ys[-1]) // 2]], np.c_[np.full(m, 10 + R), ys]])
    seg = [(0, k) for k in range(1, m + 1)] + [(k, k + 1) for k in range(1, m)]
    return pts, np.array(seg)


@st.composite
def concentric(draw):
    k = draw(st.integers(3, 12))
    # Rings at least 4 cells apart: closer rings are snap-rounded by the noding into
    # hair-thin wedges (see test_rings_one_cell_apart_snap_into_an_unconformable_wedge).
    radii = sorted(draw(st.sets(st.integers(1, 100), min_size=1, max_size=4)))
    radii = [3 + 4 * r for r in radii]
    phase = draw(st.floats(0, 1))
    c = 500
    rings = []
    for r in radii:
        ang = 2 * np.pi * (np.arange(k) + phase) / k
        ring = np.rint(np.c_[c + r * np.cos(ang), c + r * np.sin(ang)]).astype(np.int64)
        rings.append(ring)
    pts = np.vstack(rings)
    seg = [(j * k + i, j * k + (i + 1) % k) for j in range(len(rings)) for i in range(k)]
    return pts, np.array(seg)


@st.composite
def short_segments(draw):
    n = draw(st.integers(2, 25))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 40, size=(n, 2))
    b = a + rng.integers(-2, 3, size=(n, 2))
    long_a = rng.integers(0, 40, size=(3, 2))
    long_b = rng.integers(0, 40, size=(3, 2))
    pts = np.vstack([a, b, long_a, long_b]) + 3
    seg = np.r_[np.c_[np.arange(n), n + np.arange(n)],
                np.c_[2 * n + np.arange(3), 2 * n + 3 + np.arange(3)]]
    return pts, seg


def node(pts, seg):
    p, s = pmcdt.node_segments(pts, seg)
    return p, s


def run_graph(pts, seg, allow_unconformable: bool, budget: int | None = None):
    p, s = node(pts, seg)
    if len(s) == 0 or len(p) < 3:
        return
    try:
        pmcdt.validate_segments(p, s)
    except ValueError as e:  # GEOS noding left something: report it clearly
        pytest.fail(f"node_segments output is not a valid PSLG: {e}")
    try:
        conform_and_check(p, s, max_steiner=20_000, budget=budget)
    except ValueError as e:
        assert "collinear" in str(e)
    except RuntimeError as e:
        if not allow_unconformable:
            raise
        assert "cannot be conformed" in str(e) or "max_steiner" in str(e)


@settings(max_examples=examples(60))
@given(random_noded())
def test_random_noded_graphs(g):
    run_graph(*g, allow_unconformable=True)


def test_failed_piece_is_retried_after_resetting_only_its_neighbours():
    # Found by test_random_noded_graphs: a piece of segment 5, already split
    # without projection, found no grid point; resetting the segments around
    # it re-queued only their own pieces, so the piece was dropped and the
    # result returned silently with a chain edge missing from the triangles.
    # Near (19, 34) segments 3 and 5 meet at about 4 degrees with (18, 35) and
    # (19, 35) in the way: this wedge cannot be conformed on the grid, which
    # must be said (or, with a budget, kept as a constraint), never returned.
    pts = np.array([[0, 54], [33, 18], [0, 55], [15, 33], [5, 0], [19, 35], [10, 45], [39, 7]])
    seg = np.array([[0, 1], [2, 3], [4, 5], [6, 7]])
    p, s = pmcdt.node_segments(pts, seg)
    try:
        conform_and_check(p, s)
    except RuntimeError as e:
        assert "cannot be conformed" in str(e)
    r = conform_and_check(p, s, budget=50)
    assert r.constrained.size >= 1


@settings(max_examples=examples(60))
@given(st.one_of(random_noded(), fans(), short_segments()), st.integers(0, 3))
def test_budget_never_fails(g, budget):
    # With a budget, a segment that cannot (or should not) be conformed becomes a
    # constraint: the call always succeeds.
    run_graph(*g, allow_unconformable=False, budget=budget)


@settings(max_examples=examples(40))
@given(squares())
def test_grids_of_squares(g):
    run_graph(*g, allow_unconformable=False)


@settings(max_examples=examples(40))
@given(fans())
def test_fans_of_thin_wedges(g):
    # Hair-thin wedges on the grid may be impossible; the call must then say so.
    run_graph(*g, allow_unconformable=True)


@settings(max_examples=examples(40))
@given(concentric())
def test_concentric_polygons(g):
    run_graph(*g, allow_unconformable=False)


def test_rings_one_cell_apart_snap_into_an_unconformable_wedge():
    # Found by test_concentric_polygons in CI: hexagons of radii 122, 167 and 168. The noding
    # snap-rounds ring edges through the other ring's vertices, leaving two wedges of about
    # 0.34 degrees whose open ends are one cell wide. Named at first (projected splits, then
    # shells on circles, ran out of shells), they conform with shells on grid lines; with a
    # budget the call succeeds and keeps only such segments as constraints.
    k = 6
    pts = np.array([[589, 584], [472, 620], [382, 535], [411, 416], [528, 380], [618, 465],
                    [627, 619], [460, 669], [333, 550], [373, 381], [540, 331], [667, 450],
                    [627, 620], [460, 670], [332, 550], [373, 380], [540, 330], [668, 450]])
    seg = np.array([(j * k + i, j * k + (i + 1) % k) for j in range(3) for i in range(k)])
    p, s = pmcdt.node_segments(pts, seg)
    ends = [sorted(p[s[i]].tolist()) for i in range(len(s))]
    wedge = [i for i in range(len(s)) if ends[i] in
             ([[332, 550], [373, 381]], [[333, 550], [373, 381]])]
    other_wedge = [i for i in range(len(s)) if ends[i] in
                ([[627, 619], [667, 450]], [[627, 619], [668, 450]])]
    assert len(wedge) == 2 and len(other_wedge) == 2
    r = conform_and_check(p, s)
    assert np.isin(r.steiner_segment, wedge + other_wedge).any()
    r = conform_and_check(p, s, budget=100)
    assert len(r.constrained) >= 1 and set(r.constrained.tolist()) <= set(wedge + other_wedge)


@settings(max_examples=examples(40))
@given(short_segments())
def test_short_segments(g):
    run_graph(*g, allow_unconformable=True)


def test_many_segments_at_one_vertex():
    ang = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    pts = np.rint(np.c_[5000 + 4000 * np.cos(ang), 5000 + 4000 * np.sin(ang)]).astype(np.int64)
    pts = np.vstack([[[5000, 5000]], pts])
    seg = [(0, k) for k in range(1, 61)] + [(k, k % 60 + 1) for k in range(1, 61)]
    conform_and_check(pts, seg)


def test_thin_wedge_fan_terminates():
    # Three wedges of about 1/3000 rad at (10, 500), and points around them that
    # break the wedges' edges.
    pts = np.array([[10, 500], [3000, 10], [3000, 11], [3000, 13], [3000, 1000],
                    [1500, 300], [1500, 200], [2000, 180], [800, 400], [2500, 120]])
    seg = [(0, 1), (0, 2), (0, 3), (0, 4), (1, 2), (2, 3), (3, 4)]
    try:
        r = conform_and_check(pts, seg, max_steiner=50_000)
        assert r.n_steiner > 0
    except RuntimeError as e:
        assert "cannot be conformed" in str(e) or "max_steiner" in str(e)


# --------------------------------------------------------------------------
# every map of tests/data


#: Steiner points of a simple prototype conformer on the grid; ours must be fewer.
PROTOTYPE = {"counties-10m.json": 5493, "countries-50m.json": 2039,
             "nl-gemeenten.topo.json": 139, "states-10m.json": 1178}
@pytest.mark.parametrize("name", REAL_MAPS)
def test_real_maps(name):
    pytest.importorskip("CGAL")
    p, s = map_graph(name)
    r = conform_and_check(p, s, reference="cgal")
    if name in PROTOTYPE:
        assert r.n_steiner < PROTOTYPE[name]
@pytest.mark.parametrize("name", [m for m in SYNTHETIC_MAPS
                                  if m not in ("synthetic/comb", "synthetic/sharp")])
def test_synthetic_maps(name):
    p, s = map_graph(name)
    conform_and_check(p, s, reference="cgal" if len(p) > 3000 else "exact")
@pytest.mark.parametrize("name, budget", [("synthetic/comb", 4), ("synthetic/comb", 32),
                                          ("synthetic/sharp", 8), ("nl-gemeenten.topo.json", 4)])
def test_budget_keeps_thin_other_wedges_explicit(name, budget):
    p, s = map_graph(name)
    r = conform_and_check(p, s, budget=budget)
    assert np.bincount(r.steiner_segment, minlength=len(s)).max() <= budget
    if name == "synthetic/comb":
        assert r.constrained.size > 0
        assert len(r.points) < 5000  # "a few thousand points at most"
@pytest.mark.parametrize("name", ["synthetic/comb", "synthetic/sharp"])
def test_thin_other_wedges_stop_at_the_work_bound(name):
    p, s = map_graph(name)
    with pytest.raises(RuntimeError, match="max_steiner=3000"):
        pmcdt.conforming_delaunay(p, s, max_steiner=3000)


def test_per_segment_budget():
    """A budget per segment: 0 keeps a non-Delaunay segment as a constraint, -1 conforms it
    whatever it takes; the result is checked like any other."""
    pts = np.array([[0, 2], [10, 2], [5, 3], [5, 1], [0, 12], [10, 12], [5, 13], [5, 11]])
    seg = np.array([[0, 1], [4, 5]])
    r = conform_and_check(pts, seg, budget=np.array([0, -1]))
    assert r.constrained.tolist() == [0]
    assert r.n_steiner == 1 and r.steiner_segment.tolist() == [1]
    both = conform_and_check(pts, seg, budget=np.array([0, 0]))
    assert both.constrained.tolist() == [0, 1] and both.n_steiner == 0
    with pytest.raises(ValueError, match="one per segment"):
        pmcdt.conforming_delaunay(pts, seg, budget=np.array([0, 0, 0]))
    with pytest.raises(ValueError, match="segment 1 has -2"):
        pmcdt.conforming_delaunay(pts, seg, budget=np.array([0, -2]))


@settings(max_examples=examples(100), deadline=None)
@given(st.one_of(random_noded(), squares(), fans()))
def test_budget_zero_is_the_constrained_triangulation_of_the_non_delaunay_segments(case):
    """Budget 0 (the compact profile's default) takes a short path: no Steiner point, every
    segment that is not a Delaunay edge a constraint, the triangles those of the constrained
    triangulation; checked here against that definition, built independently."""
    pts, seg = case
    pts, seg = pmcdt.node_segments(pts, seg) if len(seg) else (pts, seg)
    if len(pmcdt.delaunay(pts)) == 0:
        return
    r = pmcdt.conforming_delaunay(pts, seg, budget=0)
    assert r.n_steiner == 0
    dt = {tuple(e) for e in pmcdt.delaunay_edges(pts).tolist()}
    want = [s for s, (a, b) in enumerate(np.sort(seg, axis=1).tolist()) if (a, b) not in dt]
    assert r.constrained.tolist() == want
    cdt = pmcdt.constrained_delaunay(pts, seg[want]) if want else pmcdt.delaunay(pts)
    assert triangle_set(r.triangles) == triangle_set(cdt)
    for s in range(len(seg)):
        assert r.chain(s).tolist() == seg[s].tolist()


# --------------------------------------------------------------------------
# thin wedges around one apex, against CGAL's make_conforming_Delaunay_2


def cgal_conforming_steiner(points, segments) -> int:
    """Steiner points CGAL's ``make_conforming_Delaunay_2`` adds (at doubles, not on a grid)."""
    return cgal_conforming(points, segments).number_of_vertices() - len(points)


def cgal_conforming(points, segments):
    """CGAL's conforming Delaunay triangulation of the PSLG (``make_conforming_Delaunay_2``)."""
    from CGAL.CGAL_Kernel import Point_2
    from CGAL.CGAL_Mesh_2 import (
        Mesh_2_Constrained_Delaunay_triangulation_2,
        make_conforming_Delaunay_2,
    )

    cdt = Mesh_2_Constrained_Delaunay_triangulation_2()
    handles = [cdt.insert(Point_2(float(x), float(y))) for x, y in np.asarray(points).tolist()]
    for a, b in np.asarray(segments).tolist():
        cdt.insert_constraint(handles[a], handles[b])
    make_conforming_Delaunay_2(cdt)
    return cdt


@st.composite
def apex_fans(draw):
    """Rays from one apex with gaps from `widest` down to `thinnest` degrees, of varied lengths
    (optionally closed by a rim), at scales from 10^4 to 10^8 cells."""
    k = draw(st.integers(2, 60))
    thinnest = draw(st.floats(0.01, 1.0))
    widest = draw(st.floats(thinnest, 2.0))
    R = int(10 ** draw(st.floats(4, 8)))
    spread = draw(st.sampled_from([0.0, 0.001, 0.1, 0.5]))
    rim = draw(st.booleans())
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    ang = np.radians(np.r_[0, np.cumsum(np.geomspace(widest, thinnest, k))])
    r = R * (1 - spread * rng.random(k + 1))
    c = R + 10
    pts = np.rint(np.c_[c + r * np.cos(ang), c + r * np.sin(ang)]).astype(np.int64)
    pts = np.vstack([[[c, c]], pts])
    seg = [(0, i) for i in range(1, k + 2)] + ([(i, i + 1) for i in range(1, k + 1)] if rim else [])
    return pmcdt.node_segments(pts, seg)


@settings(max_examples=examples(40), deadline=None)
@given(apex_fans())
def test_thin_wedges_cost_about_what_cgal_needs_or_are_named(fan):
    """Shells around the apex (dyadic radii shared by every segment of the fan; on grid lines
    across it where circles fail) cost points logarithmic in the length.  On 1,000 such fans
    pmcdt needed 126,000 points in all where CGAL's make_conforming_Delaunay_2 (at doubles,
    off the grid) needed 842,000 on the same fans: fewer on 417, as many on 333, more on 15
    (by a half at most, 2.6 times once: hair-thin fans 10,000 cells long, where a rounded
    shell point decides); the grid was too coarse for 235, named at once (both segments, the
    angle, the apex), never a run into max_steiner.  The shells' run, the plain projection
    run, the line shells' run and the outer shells' run are tried and the fewest points
    kept: on 1,000 fans of bench/fans.py 238,179 points where CGAL needs 852,883, more on
    one (1.21 times CGAL), hence the bound (rounded shell points decide on hair-thin fans)."""
    pts, seg = fan
    try:
        r = conform_and_check(pts, seg, reference="cgal")
    except RuntimeError as e:
        assert "cannot be conformed on the grid" in str(e), str(e)
        return
    cgal = cgal_conforming_steiner(pts, seg)
    assert r.n_steiner <= 2 * cgal + 16


def seeded_fans(n: int, seed: int):
    """`n` fans drawn like `apex_fans`, from a seeded generator (the same every run)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        k = int(rng.integers(2, 61))
        thinnest = rng.uniform(0.01, 1.0)
        widest = rng.uniform(thinnest, 2.0)
        R = int(10 ** rng.uniform(4, 8))
        spread = rng.choice([0.0, 0.001, 0.1, 0.5])
        ang = np.radians(np.r_[0, np.cumsum(np.geomspace(widest, thinnest, k))])
        r = R * (1 - spread * rng.random(k + 1))
        c = R + 10
        pts = np.rint(np.c_[c + r * np.cos(ang), c + r * np.sin(ang)]).astype(np.int64)
        pts = np.vstack([[[c, c]], pts])
        seg = [(0, i) for i in range(1, k + 2)]
        if rng.random() < 0.5:
            seg += [(i, i + 1) for i in range(1, k + 1)]
        yield pmcdt.node_segments(pts, seg)


def test_fans_need_fewer_points_than_cgal_in_all():
    """Over a fixed sample of fans: far fewer points than CGAL's make_conforming_Delaunay_2
    in all, more on none (fans 43, 179 and 223 of the 300 in bench/fans.py needed up to 1.9
    times CGAL with shells alone: the plain run is kept there), and most fans conformed
    rather than named."""
    ours = theirs = more = named = 0
    fans = list(seeded_fans(60, 2026))
    for pts, seg in fans:
        try:
            n = pmcdt.conforming_delaunay(pts, seg).n_steiner
        except RuntimeError as e:
            assert "cannot be conformed on the grid" in str(e), str(e)
            named += 1
            continue
        cgal = cgal_conforming_steiner(pts, seg)
        ours, theirs = ours + n, theirs + cgal
        more += n > cgal
    assert ours < theirs / 2
    assert more == 0
    assert named < len(fans) // 3


def test_fan_of_one_degree_wedges_is_split_at_shells_not_projections():
    """Found by the hypothesis fans: 17 wedges of 0.9 to 1.3 degrees (just above the small-angle
    threshold) were split at the projections of their blockers, staggered from ray to ray:
    711 Steiner points where CGAL needs 305.  Three rays or more in a fan of gaps below 10
    degrees are split at shared shells: 93."""
    pts = np.array([[10010, 10010], [18784, 12204], [18863, 12552], [18907, 13043], [18962, 12904],
                    [18988, 12423], [19053, 12771], [19202, 11778], [19217, 10431], [19255, 11418],
                    [19291, 11611], [19366, 10849], [19431, 12006], [19687, 10667], [19751, 12261],
                    [19760, 11295], [19779, 11094], [19923, 10239], [19976, 10010]])
    seg = [(0, i) for i in range(1, len(pts))]
    r = conform_and_check(pts, seg, reference="cgal")
    assert r.n_steiner <= cgal_conforming_steiner(pts, seg) // 2


def test_fan_of_200_wedges_down_to_a_hundredth_of_a_degree():
    """Found by hand: 200 wedges from 1 down to 0.01 degrees, rays of one length on a grid of
    10^6 cells, ran into 100,000 Steiner points (CGAL: 1,387 at doubles).  There the grid is
    too coarse for the thinnest wedges, which must be named at once; on a grid 100 times finer
    the wedges need no point at all; with a budget the thin segments travel as constraints."""
    def fan(R):
        ang = np.radians(np.r_[0, np.cumsum(np.geomspace(1.0, 0.01, 200))])
        pts = np.rint(R + 10 + R * np.c_[np.cos(ang), np.sin(ang)]).astype(np.int64)
        return np.vstack([[[R + 10, R + 10]], pts]), [(0, i) for i in range(1, 202)]

    pts, seg = fan(10**6)
    with pytest.raises(RuntimeError, match=r"cannot be conformed on the grid: they meet at "
                                           r"0\.0\d+ degrees at point 0"):
        pmcdt.conforming_delaunay(pts, seg)
    r = conform_and_check(pts, seg, budget=16)
    assert len(r.constrained) > 0
    fine = conform_and_check(*fan(10**8), reference="cgal")
    assert fine.n_steiner <= cgal_conforming_steiner(*fan(10**8))


@pytest.mark.parametrize("index, shells_alone", [(43, 160), (179, 40), (223, 72)])
def test_fans_where_shells_cost_more_than_cgal_take_the_plain_run(index, shells_alone):
    """Found by bench/fans.py: three of its 300 fans needed more points than CGAL's
    make_conforming_Delaunay_2 with shells around the apex (rounded shell points break the
    near-cocircular fan); splitting at projections alone needs at most as many as CGAL, and
    the conformer keeps the run with fewer points."""
    pts, seg = next(itertools.islice(seeded_fans(index + 1, 2026), index, None))
    r = conform_and_check(pts, seg, reference="cgal")
    assert r.n_steiner < shells_alone
    assert r.n_steiner <= cgal_conforming_steiner(pts, seg)


@pytest.mark.parametrize("index", [146, 245])
def test_fans_146_and_245_need_fewer_points_than_cgal_with_outer_shells(index):
    """Found by bench/fans.py: the two of its 300 fans where pmcdt needed more points than CGAL's
    make_conforming_Delaunay_2 (1,056 against 188 and 382 against 178).  Rays of near-equal
    length (a spread of 20 cells in 20,000) in gaps of 0.24 to 0.73 degrees, within 20 degrees
    of a grid axis: near an axis the grid points within a cell of a ray lie on a given circle
    only every few tenths of a cell, more than the r * theta**2 the Delaunay test leaves at the
    first shell (8,192: 0.15 to 0.7 cells), so the shells cascaded towards the apex; shells on
    grid lines are exact but must follow every ray's end.  Shells in the outer part of each
    piece (from 0.55 to 0.7 of it, where r * theta**2 is larger) need fewer points than CGAL;
    the conformer keeps the fewest of its runs."""
    pts, seg = next(itertools.islice(seeded_fans(index + 1, 2026), index, None))
    r = conform_and_check(pts, seg, reference="cgal")
    assert r.n_steiner < cgal_conforming_steiner(pts, seg)
