"""Tests of pmcdt.constrained_delaunay against an independent exact checker.

The checker below is pure Python on exact integers and does not import the
core: it re-implements the canonical perturbed in-circle test from the text of
docs/design.md and checks the definition of the canonical constrained
Delaunay triangulation directly (a triangulation of the convex hull using every
point, containing every constraint, every other interior edge locally
Delaunay).  The constrained Delaunay triangulation under a consistent lifting
is unique, so passing the checker means being *the* answer.
"""

from __future__ import annotations

import itertools
import json
import random
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from strategies import examples

import pmcdt
from pmcdt import constrained_delaunay, constrained_delaunay_edges
from pmcdt.constrained import DelaunayMesh
from pmcdt.geometry import normalize_triangles

DATA = Path(__file__).resolve().parent / "data"

# --------------------------------------------------------------------------
# Independent exact checker
# --------------------------------------------------------------------------


def orient(a, b, c) -> int:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def incircle_det(a, b, c, d) -> int:
    rows = []
    for p in (a, b, c):
        dx, dy = p[0] - d[0], p[1] - d[1]
        rows.append((dx, dy, dx * dx + dy * dy))
    (a1, a2, a3), (b1, b2, b3), (c1, c2, c3) = rows
    return (a1 * (b2 * c3 - b3 * c2) - a2 * (b1 * c3 - b3 * c1) + a3 * (b1 * c2 - b2 * c1))


def inside_perturbed(a, b, c, d) -> bool:
    """docs/design.md: is d inside the circumcircle of CCW (a, b, c)?"""
    det = incircle_det(a, b, c, d)
    if det != 0:
        return det > 0
    pts = (a, b, c, d)
    # Largest point lexicographically first (tuples compare by x, then y).
    for m in sorted(range(4), key=lambda i: pts[i], reverse=True):
        if m == 3:
            return False
        o = (orient(a, b, d), orient(a, d, c), orient(d, b, c))[2 - m]
        if o != 0:
            return o > 0
    return False


def hull_cycle(pts: list[tuple[int, int]]) -> list[int]:
    """Convex hull vertices in CCW order, collinear boundary points included."""
    idx = sorted(range(len(pts)), key=lambda i: pts[i])

    def half(seq):
        out: list[int] = []
        for i in seq:
            while len(out) >= 2 and orient(pts[out[-2]], pts[out[-1]], pts[i]) < 0:
                out.pop()
            out.append(i)
        return out

    lower, upper = half(idx), half(idx[::-1])
    return lower[:-1] + upper[:-1]


def is_collinear(pts) -> bool:
    return all(orient(pts[0], pts[1], p) == 0 for p in pts[2:]) if len(pts) >= 3 else True


def check_cdt(points, constraints, tris) -> None:
    """Assert that tris is the canonical constrained Delaunay triangulation."""
    pts = [tuple(int(v) for v in p) for p in np.asarray(points).reshape(-1, 2)]
    cons = {frozenset(map(int, c)) for c in np.asarray(constraints).reshape(-1, 2)}
    tris = [tuple(int(v) for v in t) for t in np.asarray(tris).reshape(-1, 3)]
    n = len(pts)
    if n < 3 or is_collinear(pts):
        assert tris == []
        return
    # Every triangle strictly counter-clockwise; each directed edge used once.
    directed: dict[tuple[int, int], int] = {}
    for k, (a, b, c) in enumerate(tris):
        assert orient(pts[a], pts[b], pts[c]) > 0, f"triangle {k} not strictly CCW"
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            assert (u, v) not in directed, f"directed edge {(u, v)} used twice"
            directed[(u, v)] = w
    # Boundary (unpaired) directed edges are exactly the hull cycle.
    hull = hull_cycle(pts)
    hull_edges = {(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))}
    boundary = {e for e in directed if (e[1], e[0]) not in directed}
    assert boundary == hull_edges, "boundary is not the convex hull"
    # Triangle count and total area: no overlap, the hull fully covered.
    h = len(hull)
    assert len(tris) == 2 * n - h - 2
    area = sum(orient(pts[a], pts[b], pts[c]) for a, b, c in tris)
    hull_area = sum(orient(pts[hull[0]], pts[hull[i]], pts[hull[i + 1]])
                    for i in range(1, h - 1))
    assert area == hull_area
    assert {v for t in tris for v in t} == set(range(n)), "a point is not used"
    # Every constraint is an edge.
    edges = {frozenset(e) for e in directed}
    missing = cons - edges
    assert not missing, f"constraints missing: {sorted(map(sorted, missing))[:5]}"
    # Every interior non-constraint edge is locally Delaunay.
    for (u, v), w in directed.items():
        if u < v and (v, u) in directed and frozenset((u, v)) not in cons:
            d = directed[(v, u)]
            assert not inside_perturbed(pts[u], pts[v], pts[w], pts[d]), \
                f"edge {(u, v)} is not locally Delaunay"


def twins(tris) -> list[int]:
    """The twin of every half-edge 3t + i (vertex i to vertex i + 1 of triangle t), or -1."""
    at = {(t[i], t[(i + 1) % 3]): 3 * k + i for k, t in enumerate(np.asarray(tris).tolist())
          for i in range(3)}
    return [at.get((b, a), -1) for (a, b) in sorted(at, key=at.get)]


def tri_set(tris, relabel=None) -> set[tuple[int, int, int]]:
    """Triangles as a set, each rotated so that its smallest index comes first."""
    out = set()
    for t in np.asarray(tris).reshape(-1, 3).tolist():
        if relabel is not None:
            t = [int(relabel[v]) for v in t]
        k = t.index(min(t))
        out.add(tuple(t[k:] + t[:k]))
    return out


def edge_set(tris) -> set[tuple[int, int]]:
    out = set()
    for a, b, c in np.asarray(tris).reshape(-1, 3).tolist():
        for u, v in ((a, b), (b, c), (c, a)):
            out.add((min(u, v), max(u, v)))
    return out


# --------------------------------------------------------------------------
# Generators of valid (non-crossing) constraint sets, checked exactly
# --------------------------------------------------------------------------


def _on_open_segment(a, b, p) -> bool:
    if orient(a, b, p) != 0:
        return False
    dot = (p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])
    return 0 < dot < (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2


def _conflict(pts, s, t) -> bool:
    """Do segments s and t (index pairs) cross, overlap or touch off an endpoint?"""
    a, b = pts[s[0]], pts[s[1]]
    c, d = pts[t[0]], pts[t[1]]
    shared = set(s) & set(t)
    if len(shared) == 2:
        return True
    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    if shared:
        # Sharing an endpoint: conflict only when collinear and overlapping.
        if o1 == 0 and o2 == 0:
            (x,) = shared
            u = s[0] if s[1] == x else s[1]
            v = t[0] if t[1] == x else t[1]
            pu, pv, px = pts[u], pts[v], pts[x]
            return (pu[0] - px[0]) * (pv[0] - px[0]) + (pu[1] - px[1]) * (pv[1] - px[1]) > 0
        return False
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return (_on_open_segment(a, b, c) or _on_open_segment(a, b, d)
            or _on_open_segment(c, d, a) or _on_open_segment(c, d, b))


def greedy_constraints(pts, candidates, limit=None) -> list[tuple[int, int]]:
    """Accept candidate segments in order while they stay a valid constraint set."""
    accepted: list[tuple[int, int]] = []
    for s in candidates:
        if s[0] == s[1]:
            continue
        a, b = pts[s[0]], pts[s[1]]
        if any(_on_open_segment(a, b, p) for p in pts):
            continue
        if any(_conflict(pts, s, t) for t in accepted):
            continue
        accepted.append(s)
        if limit is not None and len(accepted) >= limit:
            break
    return accepted


def random_pairs(n, count, rng) -> list[tuple[int, int]]:
    return [tuple(rng.sample(range(n), 2)) for _ in range(count)]


def greedy_triangulation(pts, rng) -> list[tuple[int, int]]:
    """Edges of a random triangulation: all pairs in random order, kept greedily."""
    pairs = list(itertools.combinations(range(len(pts)), 2))
    rng.shuffle(pairs)
    return greedy_constraints(pts, pairs)


def as_arrays(pts, cons):
    p = np.array(pts, dtype=np.int64).reshape(-1, 2)
    c = np.array(cons, dtype=np.int64).reshape(-1, 2)
    return p, c


# --------------------------------------------------------------------------
# Point families
# --------------------------------------------------------------------------

@st.composite
def random_points(draw, max_n=40, hi=60):
    pts = draw(st.lists(st.tuples(st.integers(0, hi), st.integers(0, hi)),
                        min_size=3, max_size=max_n, unique=True))
    return pts


@st.composite
def grid_points(draw):
    w, h = draw(st.integers(2, 7)), draw(st.integers(2, 7))
    step = draw(st.sampled_from([1, 2, 5]))
    ox, oy = draw(st.integers(0, 10)), draw(st.integers(0, 10))
    return [(ox + step * i, oy + step * j) for i in range(w) for j in range(h)]


# Radius 65 = 5 * 13 has 36 lattice points on its circle: many cocircular quads.
_CIRCLE = sorted({(x, y) for x in range(-65, 66) for y in range(-65, 66)
                  if x * x + y * y == 65 * 65})


@st.composite
def cocircular_points(draw):
    sub = draw(st.lists(st.sampled_from(_CIRCLE), min_size=4, max_size=len(_CIRCLE),
                        unique=True))
    extra = draw(st.lists(st.tuples(st.integers(-40, 40), st.integers(-40, 40)),
                          max_size=6, unique=True))
    pts = sorted(set(sub) | set(extra))
    return [(x + 100, y + 100) for x, y in pts]


families = st.one_of(random_points(), grid_points(), cocircular_points())

SETTINGS = settings(max_examples=examples(150), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------
# Properties
# --------------------------------------------------------------------------


@SETTINGS
@given(pts=families, seed=st.integers(0, 2**32 - 1), k=st.integers(0, 40))
def test_random_constraints_are_canonical_cdt(pts, seed, k):
    rng = random.Random(seed)
    cons = greedy_constraints(pts, random_pairs(len(pts), k, rng))
    p, c = as_arrays(pts, cons)
    if len(c) and len(pmcdt.delaunay(p)) == 0:
        # Found by hypothesis: constraints on three collinear points came back as an empty
        # triangulation, the constraints silently lost.
        with pytest.raises(ValueError, match="collinear"):
            constrained_delaunay(p, c)
        with pytest.raises(ValueError, match="collinear"):
            constrained_delaunay_edges(p, c)
        with pytest.raises(ValueError, match="collinear"):
            DelaunayMesh(p).constrain(c)
        return
    tris = constrained_delaunay(p, c)
    check_cdt(p, c, tris)
    edges, flag = constrained_delaunay_edges(p, c)
    assert edge_set(tris) == {tuple(e) for e in edges.tolist()}
    assert edges.tolist() == sorted(edges.tolist())
    assert {tuple(e) for e in edges[flag].tolist()} == {(min(a, b), max(a, b)) for a, b in cons}
    # The decoder's path: Delaunay first (its edges as delaunay_edges), then the constraints
    # into the same mesh, gives the same triangles in the same order, and the same edges.
    mesh = DelaunayMesh(p)
    assert mesh.triangles.tolist() == pmcdt.delaunay(p).tolist()
    dt_edges, none = mesh.edges()
    assert dt_edges.tolist() == pmcdt.delaunay_edges(p).tolist() and not none.any()
    mesh.constrain(c)
    assert mesh.triangles.tolist() == tris.tolist()
    m_edges, m_flag = mesh.edges()
    assert m_edges.tolist() == edges.tolist() and m_flag.tolist() == flag.tolist()
    assert mesh.halfedges.tolist() == twins(tris)
    with pytest.raises(RuntimeError, match="already constrained"):
        mesh.constrain(c)


@SETTINGS
@given(pts=families, seed=st.integers(0, 2**32 - 1), frac=st.floats(0, 1))
def test_subset_of_random_triangulation(pts, seed, frac):
    """Dense constraint sets; all edges of a triangulation give that triangulation back."""
    pts = pts[:22]  # the greedy triangulation is quadratic in Python
    rng = random.Random(seed)
    tri_edges = greedy_triangulation(pts, rng)
    cons = [e for e in tri_edges if rng.random() < frac]
    p, c = as_arrays(pts, cons)
    if cons and is_collinear(pts):  # no triangulation to hold them (an error, not lost)
        with pytest.raises(ValueError, match="collinear"):
            constrained_delaunay(p, c)
        return
    tris = constrained_delaunay(p, c)
    check_cdt(p, c, tris)
    if not is_collinear(pts):
        full = constrained_delaunay(p, np.array(tri_edges))
        assert edge_set(full) == {(min(a, b), max(a, b)) for a, b in tri_edges}


@SETTINGS
@given(grid=grid_points(), seed=st.integers(0, 2**32 - 1), p_diag=st.floats(0, 1))
def test_grid_with_cell_diagonals(grid, seed, p_diag):
    """Every cell of a grid is a cocircular quad: the constraints pick the diagonals."""
    rng = random.Random(seed)
    index = {q: i for i, q in enumerate(grid)}
    xs, ys = sorted({q[0] for q in grid}), sorted({q[1] for q in grid})
    cons = []
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            if rng.random() < p_diag:
                if rng.random() < 0.5:
                    cons.append((index[(xs[i], ys[j])], index[(xs[i + 1], ys[j + 1])]))
                else:
                    cons.append((index[(xs[i + 1], ys[j])], index[(xs[i], ys[j + 1])]))
    p, c = as_arrays(grid, cons)
    check_cdt(p, c, constrained_delaunay(p, c))


@SETTINGS
@given(pts=st.one_of(random_points(max_n=25), grid_points(), cocircular_points()),
       seed=st.integers(0, 2**32 - 1), k=st.integers(0, 30))
def test_order_independence(pts, seed, k):
    rng = random.Random(seed)
    cons = greedy_constraints(pts, random_pairs(len(pts), k, rng))
    p, c = as_arrays(pts, cons)
    base = constrained_delaunay(p, c)
    perm = np.array(rng.sample(range(len(pts)), len(pts)))  # new index i holds old perm[i]
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    c2 = inv[c] if len(c) else c
    c2 = c2[rng.sample(range(len(c2)), len(c2))] if len(c2) else c2
    if len(c2):
        flip = np.array([rng.random() < 0.5 for _ in range(len(c2))])
        c2[flip] = c2[flip][:, ::-1]
    other = constrained_delaunay(p[perm], c2)
    # Same triangles after relabelling: relabelled back, exactly the same array.
    assert tri_set(other, relabel=perm) == tri_set(base)
    assert np.array_equal(normalize_triangles(perm[other]).triangles, base)


@SETTINGS
@given(pts=families, seed=st.integers(0, 2**32 - 1), frac=st.floats(0, 1))
def test_delaunay_edges_as_constraints_give_delaunay(pts, seed, frac):
    rng = random.Random(seed)
    p = np.array(pts)
    d = pmcdt.delaunay(p)
    assert np.array_equal(constrained_delaunay(p, np.empty((0, 2), int)), d)
    assert np.array_equal(constrained_delaunay(p, []), d)
    de = pmcdt.delaunay_edges(p)
    cons = de[[rng.random() < frac for _ in range(len(de))]] if len(de) else de
    assert tri_set(constrained_delaunay(p, cons)) == tri_set(d)
    edges, flag = constrained_delaunay_edges(p, cons)
    assert np.array_equal(edges, de)
    assert int(flag.sum()) == len(cons)


@SETTINGS
@given(pts=st.one_of(random_points(max_n=20, hi=12), grid_points(), cocircular_points()),
       seed=st.integers(0, 2**32 - 1), k=st.integers(1, 12))
def test_validation_matches_independent_check(pts, seed, k):
    """Unfiltered random segments: an error exactly when invalid, naming a real fault."""
    rng = random.Random(seed)
    cons = random_pairs(len(pts), k, rng)
    key = [frozenset(s) for s in cons]
    valid = (len(set(key)) == len(key)
             and not any(_on_open_segment(pts[a], pts[b], q) for a, b in cons for q in pts)
             and not any(_conflict(pts, s, t) for s, t in itertools.combinations(cons, 2)))
    event("valid" if valid else "invalid")
    p, c = as_arrays(pts, cons)
    if valid and len(pmcdt.delaunay(p)) == 0:  # collinear: no triangulation to hold them
        with pytest.raises(ValueError, match="collinear"):
            constrained_delaunay(p, c)
        return
    if valid:
        check_cdt(p, c, constrained_delaunay(p, c))
        return
    with pytest.raises(ValueError) as info:
        constrained_delaunay(p, c)
    msg = str(info.value)
    if m := re.match(r"constraints (\d+) and (\d+) are duplicates", msg):
        assert key[int(m[1])] == key[int(m[2])]
    elif m := re.match(r"constraints (\d+) \(joining points (\d+) and (\d+)\) and (\d+) "
                       r"\(joining points (\d+) and (\d+)\) cross$", msg):
        i, j = int(m[1]), int(m[4])
        assert cons[i] == (int(m[2]), int(m[3])) and cons[j] == (int(m[5]), int(m[6]))
        assert _conflict(pts, cons[i], cons[j])
    elif m := re.match(r"constraint (\d+) \(joining points (\d+) and (\d+)\) passes through "
                       r"point (\d+) at \((\d+), (\d+)\)$", msg):
        i, v = int(m[1]), int(m[4])
        assert cons[i] == (int(m[2]), int(m[3]))
        assert pts[v] == (int(m[5]), int(m[6]))
        assert _on_open_segment(pts[cons[i][0]], pts[cons[i][1]], pts[v])
    else:
        pytest.fail(f"unexpected message: {msg}")


@pytest.mark.parametrize("seed", range(4))
def test_sheared_delaunay_edges_as_constraints(seed):
    """Dense, long constraints at scale: the Delaunay edges of a sheared copy of the points.

    A shear maps segments to segments and keeps crossings, so the Delaunay
    triangulation of the sheared points is a (far from Delaunay) triangulation
    of the originals.  All of its edges as constraints must give it back
    exactly; a random half must give a valid canonical CDT.
    """
    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, 1 << 12, (3000, 2)), axis=0) if seed % 2 else \
        np.unique(rng.integers(0, 1 << 20, (3000, 2)), axis=0)
    shear = np.array([[1, 7], [0, 1]]) if seed < 2 else np.array([[1, 0], [-3, 1]])
    moved = pts @ shear.T
    moved -= moved.min(axis=0)
    other = pmcdt.delaunay(moved)
    tri_edges = pmcdt.delaunay_edges(moved)
    full = constrained_delaunay(pts, tri_edges)
    assert tri_set(full) == tri_set(other)
    half = tri_edges[rng.random(len(tri_edges)) < 0.5]
    check_cdt(pts, half, constrained_delaunay(pts, half))


def test_collinear_points():
    pts = [(3 * i, 2 * i) for i in range(6)]
    rng = random.Random(1)
    rng.shuffle(pts)
    order = sorted(range(6), key=lambda i: pts[i])
    chain = [(order[i], order[i + 1]) for i in range(5)]
    assert constrained_delaunay(pts, []).shape == (0, 3)
    # Constraints on collinear points have no triangulation to live in: an error, not an
    # empty result that loses them.
    with pytest.raises(ValueError, match="all collinear"):
        constrained_delaunay(pts, chain)
    with pytest.raises(ValueError, match=rf"passes through point {order[1]} at \(3, 2\)"):
        constrained_delaunay(pts, [(order[0], order[2])])
    # One point off the line: a fan; the chain edges are hull edges.
    pts2 = pts + [(0, 10)]
    tris = constrained_delaunay(pts2, chain + [(6, order[5])])
    check_cdt(pts2, chain + [(6, order[5])], tris)
    with pytest.raises(ValueError, match="passes through point"):
        constrained_delaunay(pts2, [(order[0], order[5])])


@settings(max_examples=examples(40), deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(5, 60), k=st.integers(1, 40))
def test_matches_triangle_in_general_position(seed, n, k):
    triangle = pytest.importorskip("triangle")
    rng = random.Random(seed)
    pts = list({(rng.randrange(1 << 20), rng.randrange(1 << 20)) for _ in range(n)})
    cons = greedy_constraints(pts, random_pairs(len(pts), k, rng))
    p, c = as_arrays(pts, cons)
    ours = constrained_delaunay(p, c)
    check_cdt(p, c, ours)
    inp = {"vertices": p.astype(float)}
    if len(c):
        inp["segments"] = c.astype(np.int32)
    ref = triangle.triangulate(inp, "pcQ")
    assert len(ref["vertices"]) == len(p)  # no Steiner points
    ref_tris = ref["triangles"]
    # Triangle breaks cocircular ties its own way: flip them to the canonical rule
    # (random 20-bit coordinates are almost always in general position).
    ref_edges = edge_set(ref_tris)
    if ref_edges != edge_set(ours):
        ref_tris = canonical_flip(p, c, ref_tris)
    assert edge_set(ref_tris) == edge_set(ours)


@settings(max_examples=examples(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=st.one_of(grid_points(), cocircular_points()), seed=st.integers(0, 2**32 - 1),
       k=st.integers(0, 25))
def test_matches_triangle_flipped_on_degenerate_input(pts, seed, k):
    """Grids and cocircular sets: Triangle's CDT, Lawson-flipped to the canonical rule."""
    triangle = pytest.importorskip("triangle")
    rng = random.Random(seed)
    cons = greedy_constraints(pts, random_pairs(len(pts), k, rng))
    p, c = as_arrays(pts, cons)
    inp = {"vertices": p.astype(float)}
    if len(c):
        inp["segments"] = c.astype(np.int32)
    ref = triangle.triangulate(inp, "pcQ")
    assert len(ref["vertices"]) == len(p)
    assert edge_set(canonical_flip(p, c, ref["triangles"])) == edge_set(constrained_delaunay(p, c))


def canonical_flip(points, constraints, tris):
    """Lawson-flip a constrained triangulation to the canonical rule (pure Python)."""
    pts = [tuple(map(int, q)) for q in points]
    cons = {frozenset(map(int, e)) for e in np.asarray(constraints).reshape(-1, 2)}
    tris = [list(map(int, t)) for t in tris]
    for t in tris:
        if orient(*(pts[v] for v in t)) < 0:
            t[1], t[2] = t[2], t[1]
    changed = True
    while changed:
        changed = False
        where = {}
        for k, (a, b, c) in enumerate(tris):
            for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
                where[(u, v)] = (k, w)
        for (u, v), (k, w) in where.items():
            if (v, u) not in where or frozenset((u, v)) in cons:
                continue
            j, d = where[(v, u)]
            if inside_perturbed(pts[u], pts[v], pts[w], pts[d]):
                tris[k], tris[j] = [w, u, d], [d, v, w]
                changed = True
                break
    return np.array(tris)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------

SQUARE = [(0, 0), (10, 0), (10, 10), (0, 10), (5, 5)]


def test_crossing_constraints_named():
    with pytest.raises(ValueError, match=r"constraints 0 \(joining points 0 and 1\) and 2 "
                                         r"\(joining points 3 and 2\) cross"):
        constrained_delaunay([(0, 0), (10, 10), (10, 0), (0, 10)], [(0, 1), (2, 1), (3, 2)])
    pts = [(0, 0), (10, 10), (10, 0), (0, 10), (20, 5)]
    with pytest.raises(ValueError, match=r"constraints 1 \(joining points 0 and 1\) and 2 "
                                         r"\(joining points 2 and 3\) cross"):
        constrained_delaunay(pts, [(2, 4), (0, 1), (2, 3)])


def test_constraint_through_point_named():
    with pytest.raises(ValueError, match=r"constraint 1 \(joining points 0 and 2\) passes "
                                         r"through point 4 at \(5, 5\)"):
        constrained_delaunay(SQUARE, [(0, 1), (0, 2)])
    # Collinear overlap of two constraints is a constraint through a point.
    with pytest.raises(ValueError, match=r"constraint 0 \(joining points 0 and 2\) passes "
                                         r"through point 4"):
        constrained_delaunay(SQUARE, [(0, 2), (0, 4)])


@pytest.mark.parametrize("cons, message", [
    ([(0, 1), (1, 0)], r"constraints 0 and 1 are duplicates: both join points 0 and 1"),
    ([(0, 1), (2, 3), (2, 3)], r"constraints 1 and 2 are duplicates"),
    ([(0, 5)], r"point index outside \[0, 5\) at rows 0"),
    ([(0, 1), (-1, 2)], r"point index outside \[0, 5\) at rows 1"),
    ([(0, 1), (3, 3)], r"constraint 1 \(joining points 3 and 3\) has zero length"),
    ([(0, 1, 2)], r"expected an \(S, 2\) array"),
    ([(0.0, 1.0)], r"expected integer point indices"),
])
def test_bad_constraints(cons, message):
    with pytest.raises(ValueError, match=message):
        constrained_delaunay(SQUARE, cons)


def test_core_validates_on_its_own():
    """The compiled core rejects the same inputs (the conforming code calls it directly)."""
    from pmcdt import _core
    p = np.array(SQUARE, dtype=np.int32)
    for cons, message in [([(0, 1), (1, 0)], "constraints 0 and 1 are duplicates"),
                          ([(0, 7)], r"constraint 0 \(joining points 0 and 7\): point index 7"),
                          ([(2, 2)], "constraint 0 .* has zero length")]:
        with pytest.raises(ValueError, match=message):
            _core.DelaunayMesh(p).constrain(np.array(cons, dtype=np.int32))


def test_bad_points():
    with pytest.raises(ValueError, match="duplicate points"):
        constrained_delaunay([(0, 0), (1, 0), (0, 1), (1, 0)], [(0, 1)])
    with pytest.raises(ValueError, match="outside"):
        constrained_delaunay([(0, 0), (1, 0), (0, -1)], [(0, 1)])


# --------------------------------------------------------------------------
# The comb: thin corridors one cell wide
# --------------------------------------------------------------------------


def load_polygon_edges(path: Path):
    """Points (shifted onto the grid) and unique ring edges of a GeoJSON polygon map."""
    features = json.loads(path.read_text())["features"]
    index: dict[tuple[int, int], int] = {}
    edges = set()
    for f in features:
        g = f["geometry"]
        polys = g["coordinates"] if g["type"] == "MultiPolygon" else [g["coordinates"]]
        for poly in polys:
            for ring in poly:
                ids = [index.setdefault((int(x), int(y)), len(index)) for x, y in ring]
                for a, b in zip(ids[:-1], ids[1:], strict=True):
                    if a != b:
                        edges.add((min(a, b), max(a, b)))
    pts = np.array(list(index), dtype=np.int64)
    pts -= pts.min(axis=0)
    return pts, np.array(sorted(edges), dtype=np.int64)


def test_comb():
    path = DATA / "synthetic" / "comb.geojson"
    pts, cons = load_polygon_edges(path)
    assert len(pts) > 1000
    edges, flag = constrained_delaunay_edges(pts, cons)
    assert int(flag.sum()) == len(cons)
    assert {tuple(e) for e in edges[flag].tolist()} == {tuple(e) for e in cons.tolist()}
    tris = constrained_delaunay(pts, cons)
    check_cdt(pts, cons, tris)
    # The comb's teeth are far from Delaunay: the constraints do change the mesh.
    assert edge_set(tris) != edge_set(pmcdt.delaunay(pts))


def load_topojson_edges(path: Path):
    """Points and unique segments of the integer arcs of a quantized TopoJSON file."""
    topo = json.loads(path.read_text())
    index: dict[tuple[int, int], int] = {}
    edges = set()
    for arc in topo["arcs"]:
        x = y = 0
        ids = []
        for dx, dy in arc:
            x, y = x + dx, y + dy
            ids.append(index.setdefault((x, y), len(index)))
        for a, b in zip(ids[:-1], ids[1:], strict=True):
            if a != b:
                edges.add((min(a, b), max(a, b)))
    pts = np.array(list(index), dtype=np.int64)
    return pts - pts.min(axis=0), np.array(sorted(edges), dtype=np.int64)


def test_real_map_states():
    """us-atlas states-10m: its arcs are clean (no crossing), 11,358 constraints."""
    path = DATA / "real" / "states-10m.json"
    pts, cons = load_topojson_edges(path)
    edges, flag = constrained_delaunay_edges(pts, cons)
    assert {tuple(e) for e in edges[flag].tolist()} == {tuple(e) for e in cons.tolist()}
    tris = constrained_delaunay(pts, cons)
    check_cdt(pts, cons, tris)
    # Some map edges are not Delaunay edges (that is why the constraints matter).
    assert not {tuple(e) for e in cons.tolist()} <= edge_set(pmcdt.delaunay(pts))


def test_real_map_with_crossings_is_rejected():
    """counties-10m has proper crossings and arcs through other arcs' vertices
    (data/SOURCES.md): a ValueError names one such fault, which must be genuine."""
    path = DATA / "real" / "counties-10m.json"
    pts, cons = load_topojson_edges(path)
    with pytest.raises(ValueError, match=r"constraints? \d+ .*(cross|passes through)") as info:
        constrained_delaunay(pts, cons)
    p = [tuple(map(int, q)) for q in pts]
    m = re.match(r"constraints (\d+) \(.*\) and (\d+) \(", str(info.value))
    if m:
        assert _conflict(p, tuple(cons[int(m[1])]), tuple(cons[int(m[2])]))
        return
    m = re.match(r"constraint (\d+) .* passes through point (\d+) ", str(info.value))
    (a, b), c = cons[int(m[1])], int(m[2])
    assert orient(p[a], p[b], p[c]) == 0 and c not in (a, b)
