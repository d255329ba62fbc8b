"""The reference checker itself: its predicates are right and it rejects broken triangulations.

A checker that accepts everything would make every other Delaunay test pass,
so it gets its own tests: the determinant against exact rational geometry, the
perturbation against an explicit (exactly evaluated) lifting, the hull against
brute force, and every fault kind against a deliberately broken triangulation.
"""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest
import strategies as S
from hypothesis import assume, given
from hypothesis import strategies as st
from reference import (
    TriangulationError,
    check_delaunay,
    check_triangulation,
    hull_boundary,
    incircle_det,
    incircle_dets,
    incircle_perturbed,
    orient,
    triangle_set,
)

import pmcdt

coord = st.integers(0, S.MAX)
small = st.integers(0, 12)


def _det(m: list[list[int]]) -> int:
    """Exact determinant by Laplace expansion (fine for 4 x 4)."""
    if len(m) == 1:
        return m[0][0]
    return sum((-1) ** j * m[0][j] * _det([row[:j] + row[j + 1:] for row in m[1:]])
               for j in range(len(m)))


def lifted_inside(a, b, c, d) -> bool:
    """In-circle by the explicit perturbed lifting, evaluated exactly.

    Each point goes to ``(x, y, K (x^2 + y^2) + delta, 1)`` with the largest
    point (lexicographically) lifted by 2^150, the next by 2^100, then 2^50,
    then 1, and K = 2^250.  The 4 x 4 determinant is linear in the lifted
    column, so it is ``K * det + sum(delta_i * cofactor_i)``; cofactors are
    orientations, below 2^62 in magnitude, so each scale dominates all smaller
    ones and the sign is that of the infinitesimal perturbation.
    """
    quad = [a, b, c, d]
    rank = sorted(range(4), key=lambda i: quad[i], reverse=True)
    delta = [0] * 4
    for k, i in enumerate(rank):
        delta[i] = 1 << (150 - 50 * k)
    rows = [[x, y, (1 << 250) * (x * x + y * y) + delta[i], 1] for i, (x, y) in enumerate(quad)]
    return _det(rows) > 0


def circumcircle_side(a, b, c, d) -> int:
    """+1 inside, 0 on, -1 outside, from the rational circumcentre (a, b, c not collinear)."""
    (ax, ay), (bx, by), (cx, cy) = a, b, c
    den = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = Fraction((ax * ax + ay * ay) * (by - cy) + (bx * bx + by * by) * (cy - ay)
                  + (cx * cx + cy * cy) * (ay - by), den)
    uy = Fraction((ax * ax + ay * ay) * (cx - bx) + (bx * bx + by * by) * (ax - cx)
                  + (cx * cx + cy * cy) * (bx - ax), den)
    r2 = (ax - ux) ** 2 + (ay - uy) ** 2
    d2 = (d[0] - ux) ** 2 + (d[1] - uy) ** 2
    return (d2 < r2) - (d2 > r2)


# --------------------------------------------------------------------------
# Predicates.


@given(st.tuples(coord, coord), st.tuples(coord, coord), st.tuples(coord, coord),
       st.tuples(coord, coord))
def test_incircle_det_matches_rational_circumcircle(a, b, c, d):
    o = orient(a, b, c)
    assume(o != 0)
    if o < 0:
        b, c = c, b
    det = incircle_det(a, b, c, d)
    assert (det > 0) - (det < 0) == circumcircle_side(a, b, c, d)


@given(st.sampled_from(S.PYTHAGOREAN_RADII), st.randoms(use_true_random=False),
       st.tuples(st.integers(1105, S.MAX - 1105), st.integers(1105, S.MAX - 1105)))
def test_perturbation_matches_explicit_lifting_on_cocircular_quads(r, rng, centre):
    a, b, c, d = rng.sample(S.circle(r, *centre), 4)
    if orient(a, b, c) < 0:
        b, c = c, b
    assert incircle_det(a, b, c, d) == 0
    assert incircle_perturbed(a, b, c, d) == lifted_inside(a, b, c, d)
    # Seen from the other triangle of the quad the answer must agree.
    assert circumcircle_side(a, b, c, d) == 0


@given(st.lists(st.tuples(small, small), min_size=4, max_size=4, unique=True))
def test_perturbation_matches_explicit_lifting_on_small_quads(quad):
    a, b, c, d = quad
    assume(orient(a, b, c) != 0)
    if orient(a, b, c) < 0:
        b, c = c, b
    assert incircle_perturbed(a, b, c, d) == lifted_inside(a, b, c, d)


@given(st.lists(st.tuples(st.tuples(coord, coord), st.tuples(small, small)), min_size=1,
                max_size=30), st.booleans())
def test_vectorised_dets_equal_scalar_dets(quads, tiny):
    # Four points per quad: either anywhere (object path) or within a tiny box (int64 path).
    pts, idx = [], []
    for base, off in quads:
        k = len(pts)
        if tiny:
            bx, by = min(base[0], S.MAX - 12), min(base[1], S.MAX - 12)
            pts += [(bx + off[0], by), (bx, by + off[1]), (bx + off[1], by + off[0]), (bx, by)]
        else:
            pts += [base, off, (base[1], base[0]), (S.MAX - off[0], off[1])]
        idx.append((k, k + 1, k + 2, k + 3))
    cols = np.array(idx, dtype=np.int64).T
    got = incircle_dets(np.array(pts, dtype=np.int64), *cols)
    assert got == [incircle_det(*(pts[i] for i in q)) for q in idx]


def test_int64_path_bound_is_tight_enough():
    # The extreme quad of the int64 path: spread just below 2^14 in every coordinate.
    s = (1 << 14) - 1
    pts = [(0, 0), (s, 0), (0, s), (s, s // 2)]
    got = incircle_dets(np.array(pts), *np.array([[0], [1], [2], [3]]))
    assert got == [incircle_det(*pts)]


@given(st.lists(st.tuples(small, small), min_size=1, max_size=25, unique=True))
def test_hull_boundary_matches_brute_force(pts):
    hull = hull_boundary(pts)
    n = len(pts)
    if n < 3 or all(orient(pts[0], pts[1], p) == 0 for p in pts):
        assert hull == []
        return
    # (i, j) is a boundary edge iff every point is left of or on the line i -> j
    # and no point lies strictly between i and j on it.
    brute = set()
    for i in range(n):
        for j in range(n):
            if i == j or any(orient(pts[i], pts[j], p) < 0 for p in pts):
                continue
            between = any(orient(pts[i], pts[j], p) == 0 and p not in (pts[i], pts[j])
                          and min(pts[i], pts[j]) < p < max(pts[i], pts[j]) for p in pts)
            if not between:
                brute.add((i, j))
    assert {(hull[k - 1], hull[k]) for k in range(len(hull))} == brute
    assert len(set(hull)) == len(hull)


# --------------------------------------------------------------------------
# The checker rejects broken triangulations, with the right diagnosis.


def flip(tris: list[tuple[int, int, int]], u: int, v: int) -> list[tuple[int, int, int]]:
    """Flip the interior edge (u, v) of a counter-clockwise triangle list."""
    out = [tuple(t) for t in tris]
    found = {}
    for k, (a, b, c) in enumerate(out):
        for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
            if (x, y) in ((u, v), (v, u)):
                found[(x, y)] = (k, z)
    (i, c), (j, d) = found[(u, v)], found[(v, u)]
    out[i], out[j] = (c, d, v), (d, c, u)
    return out


def interior_edges(tris):
    directed = {(a, b) for t in tris for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    return sorted((a, b) for a, b in directed if a < b and (b, a) in directed)


def reject(points, tris, kind: str, *fragments: str) -> TriangulationError:
    with pytest.raises(TriangulationError) as info:
        check_delaunay(points, tris)
    assert info.value.kind == kind, str(info.value)
    for f in fragments:
        assert f in str(info.value)
    return info.value


SQUARE = [(0, 0), (4, 0), (0, 4), (4, 4)]


def test_accepts_the_canonical_square_diagonal():
    assert check_delaunay(SQUARE, [(0, 1, 2), (1, 3, 2)])["cocircular_edges"] == 1


def test_rejects_the_other_square_diagonal_by_the_perturbation():
    reject(SQUARE, [(0, 1, 3), (0, 3, 2)], "not_delaunay", "edge (0, 3)", "perturbation")


def test_rejects_a_flipped_illegal_edge():
    pts = S.uniform(300, 0, 10_000, seed=1)
    tris = [tuple(t) for t in pmcdt.delaunay(np.array(pts)).tolist()]
    check_delaunay(pts, tris)
    rng = random.Random(2)
    flipped = 0
    for u, v in rng.sample(interior_edges(tris), 60):
        broken = flip(tris, u, v)
        # Only a convex quad can be flipped into another triangulation.
        if any(orient(*(pts[k] for k in t)) <= 0 for t in broken):
            continue
        err = reject(pts, broken, "not_delaunay", "det = ")
        flipped += 1
        assert "is not locally Delaunay" in str(err)
    assert flipped > 20


def test_rejects_every_single_flip_of_a_grid_edge():
    pts = S.grid(6, 5, ox=7, oy=3)
    tris = [tuple(t) for t in pmcdt.delaunay(np.array(pts)).tolist()]
    cocircular = 0
    for u, v in interior_edges(tris):
        broken = flip(tris, u, v)
        if all(orient(*(pts[k] for k in t)) > 0 for t in broken):
            err = reject(pts, broken, "not_delaunay")
            cocircular += "perturbation" in str(err)
    assert cocircular == 5 * 4  # every cell diagonal, rejected by the perturbation alone


def test_rejects_a_missing_triangle():
    pts = S.grid(5, 5)
    tris = pmcdt.delaunay(np.array(pts)).tolist()
    centre = 12  # (2, 2): interior, so dropping one of its triangles leaves a hole
    k = next(i for i, t in enumerate(tris) if centre in t)
    reject(pts, tris[:k] + tris[k + 1:], "boundary", "a hole")


def test_rejects_a_missing_triangle_at_a_corner():
    pts = S.grid(5, 5)
    tris = pmcdt.delaunay(np.array(pts)).tolist()
    # The corner (0, 0) lies in exactly one triangle: dropping it leaves the point out.
    k = next(i for i, t in enumerate(tris) if 0 in t)
    reject(pts, tris[:k] + tris[k + 1:], "unused_point", "points 0 (0, 0)")


def test_rejects_a_clockwise_triangle():
    tris = pmcdt.delaunay(np.array(SQUARE)).tolist()
    tris[1] = tris[1][::-1]
    reject(SQUARE, tris, "orientation", "triangle 1", "clockwise")


def test_rejects_a_degenerate_triangle():
    pts = [(0, 0), (1, 0), (2, 0), (1, 1)]
    reject(pts, [(0, 1, 3), (1, 2, 3), (0, 1, 2)], "orientation", "triangle 2", "zero area")


def test_rejects_a_point_left_out():
    pts = S.uniform(50, 0, 1000, seed=3)
    inner = hull_boundary(pts)
    left_out = next(i for i in range(len(pts)) if i not in inner)
    rest = [p for i, p in enumerate(pts) if i != left_out]
    tris = pmcdt.delaunay(np.array(rest))
    relabel = np.array([i for i in range(len(pts)) if i != left_out])
    reject(pts, relabel[tris], "unused_point", f"points {left_out} {pts[left_out]}")


def test_rejects_overlapping_triangles():
    pts = [(0, 0), (4, 0), (0, 4), (4, 4), (1, 1)]
    tris = pmcdt.delaunay(np.array(pts)).tolist()
    reject(pts, tris + [tris[0]], "overlap", "runs the same way")


def test_rejects_a_boundary_that_skips_a_collinear_hull_point():
    # (1, 0) is on the hull side; a triangle spanning it leaves it out of the boundary.
    pts = [(0, 0), (1, 0), (2, 0), (1, 2)]
    reject(pts, [(0, 2, 3), (0, 1, 3)], "overlap")
    reject(pts, [(0, 2, 3)], "unused_point", "points 1 (1, 0)")


def test_rejects_an_index_out_of_range():
    reject(SQUARE, [(0, 1, 2), (1, 4, 2)], "index", "1 (1, 4, 2)")


def test_rejects_triangles_on_collinear_points():
    reject([(0, 0), (1, 1), (2, 2)], [(0, 1, 2)], "collinear")


def test_rejects_a_wrong_hull():
    # A valid triangulation of a non-convex region: the hull triangle is missing.
    pts = [(0, 0), (4, 0), (2, 1), (2, 4)]
    reject(pts, [(0, 2, 3), (2, 1, 3)], "boundary", "(0, 1)")


def test_duplicate_points_are_not_a_valid_input():
    with pytest.raises(TriangulationError, match="points 0 and 2"):
        check_triangulation([(0, 0), (1, 0), (0, 0)], [])


def test_triangle_set_is_rotation_invariant_but_orientation_aware():
    assert triangle_set([(3, 1, 2)]) == triangle_set([(1, 2, 3)])
    assert triangle_set([(1, 3, 2)]) != triangle_set([(1, 2, 3)])
    assert triangle_set([(1, 3, 2)], orientation=False) == triangle_set([(1, 2, 3)],
                                                                        orientation=False)
