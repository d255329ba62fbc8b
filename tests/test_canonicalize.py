"""pmcdt.canonicalize: foreign triangulations become delaunay's; invalid ones are refused."""

from __future__ import annotations

import random

import numpy as np
import pytest
import strategies as S
from hypothesis import event, given
from hypothesis import strategies as st
from reference import TriangulationError, check_triangulation, orient, triangle_set

import pmcdt

scipy_spatial = pytest.importorskip("scipy.spatial")
triangle = pytest.importorskip("triangle")

Points = list[tuple[int, int]]


def scipy_triangles(points: Points) -> np.ndarray:
    """Qhull's Delaunay triangles (scipy), for points translated to the origin.

    Qhull works in doubles; on a grid offset near 2^30 it drops most points as
    "coplanar" (see the qhull_loses_points_near_2_30 fixture).  Translating
    keeps the geometry (every predicate is translation invariant) while the
    caller still hands canonicalize the original coordinates.
    """
    p = np.array(points, dtype=np.int64)
    return scipy_spatial.Delaunay((p - p.min(axis=0)).astype(np.float64)).simplices


def triangle_triangles(points: Points) -> np.ndarray:
    """Shewchuk's Triangle with no switches: a Delaunay triangulation, no Steiner points."""
    out = triangle.triangulate({"vertices": np.array(points, dtype=np.float64)}, "")
    assert len(out["vertices"]) == len(points)  # no Steiner points were added
    return out["triangles"]


def assert_canonicalizes(points: Points, triangles: np.ndarray) -> None:
    expected = pmcdt.delaunay(np.array(points))
    got = pmcdt.canonicalize(np.array(points), triangles)
    assert got.dtype == np.int32 and got.shape == expected.shape
    assert triangle_set(got) == triangle_set(expected)


def is_valid(points: Points, triangles, record: bool = True) -> bool:
    """The reference's verdict on a triangulation, clockwise triangles reoriented first.

    With `record`, the fault kind is a hypothesis event (shown by
    ``--hypothesis-show-statistics``), so one can see what the generators hit.
    """
    tris = [tuple(t) for t in np.asarray(triangles).reshape(-1, 3).tolist()]
    tris = [t[::-1] if all(0 <= v < len(points) for v in t)
            and orient(*(points[v] for v in t)) < 0 else t for t in tris]
    try:
        check_triangulation(points, tris)
    except TriangulationError as e:
        if record:
            event(f"invalid: {e.kind}")
        return False
    return True


@pytest.fixture
def qhull_loses_points_near_2_30() -> Points:
    """A grid at the top of the range, where Qhull (in doubles) drops most points."""
    return S.grid(30, 30, ox=S.MAX - 29, oy=S.MAX - 29)


# --------------------------------------------------------------------------
# Foreign libraries on degenerate sets.

DEGENERATE_SETS = {
    "grid": S.grid(25, 25),
    "grid-shuffled": random.Random(5).sample(S.grid(20, 30, 3, 2, 1000, 77), 600),
    "grid-sheared": S.grid(15, 15, 2, 1, 10, 10, shear=1),
    "circle-1105": S.circle(1105, 5000, 5000),
    "concentric": S.dedupe(S.circle(65, 400, 400) + S.circle(325, 400, 400)
                           + S.circle(25, 400, 400) + [(400, 400)]),
    "cadastre": S.cadastre_like(12, 9, [10, 10, 25, 5], [8, 16], 0, 0),
    "hull-runs": S.dedupe(S.grid(40, 2, 1, 39) + S.grid(2, 40, 39, 1) + [(7, 9), (20, 21)]),
    "top-of-range": S.grid(20, 20, ox=S.MAX - 19, oy=S.MAX - 19),
    "corners": [(0, 0), (S.MAX, 0), (0, S.MAX), (S.MAX, S.MAX), (1 << 29, 1 << 29)],
}


@pytest.mark.parametrize("name", sorted(DEGENERATE_SETS))
def test_scipy_output_canonicalizes_to_delaunay(name):
    pts = DEGENERATE_SETS[name]
    assert_canonicalizes(pts, scipy_triangles(pts))


@pytest.mark.parametrize("name", sorted(DEGENERATE_SETS))
def test_triangle_output_canonicalizes_to_delaunay(name):
    pts = DEGENERATE_SETS[name]
    assert_canonicalizes(pts, triangle_triangles(pts))


def test_qhull_really_loses_points_untranslated(qhull_loses_points_near_2_30):
    # Documents why scipy_triangles translates: without it the input is invalid,
    # and canonicalize must say which point is missing rather than guess.
    pts = qhull_loses_points_near_2_30
    d = scipy_spatial.Delaunay(np.array(pts, dtype=np.float64))
    if len(np.unique(d.simplices)) == len(pts):
        pytest.skip("this Qhull keeps every point near 2^30")
    with pytest.raises(ValueError, match=r"point \d+ is not a vertex"):
        pmcdt.canonicalize(pts, d.simplices)
    assert_canonicalizes(pts, scipy_triangles(pts))


@given(S.point_sets())
def test_scipy_on_degenerate_families(points):
    if len(pmcdt.delaunay(points)) == 0:
        return  # Qhull refuses flat input; the empty case is tested elsewhere
    try:
        tris = scipy_triangles(points)
    except scipy_spatial.QhullError:
        return  # Qhull (doubles) calls nearly flat sets flat: 3 points 1 wide, 2^30 tall
    if not is_valid(points, tris):
        # Qhull in doubles can still be wrong; canonicalize must then refuse it.
        with pytest.raises(ValueError, match="not a triangulation"):
            pmcdt.canonicalize(points, tris)
        return
    assert_canonicalizes(points, tris)


@given(S.point_sets())
def test_triangle_on_degenerate_families(points):
    if len(pmcdt.delaunay(points)) == 0:
        return
    assert_canonicalizes(points, triangle_triangles(points))


# --------------------------------------------------------------------------
# Any triangulation: random flips away from the canonical one, shuffled and reoriented.


def random_triangulation(points: Points, rng: random.Random, flips: int) -> list[list[int]]:
    """A random valid triangulation: the canonical one after random convex-quad flips."""
    tris = [tuple(t) for t in pmcdt.delaunay(np.array(points)).tolist()]
    for _ in range(flips):
        directed = {}
        for k, (a, b, c) in enumerate(tris):
            for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
                directed[(u, v)] = (k, w)
        interior = [e for e in directed if e[0] < e[1] and (e[1], e[0]) in directed]
        if not interior:
            break
        u, v = rng.choice(interior)
        (i, c), (j, d) = directed[(u, v)], directed[(v, u)]
        new_i, new_j = (c, d, v), (d, c, u)
        if orient(*(points[x] for x in new_i)) > 0 and orient(*(points[x] for x in new_j)) > 0:
            tris[i], tris[j] = new_i, new_j
    out = [list(t) for t in tris]
    rng.shuffle(out)
    for t in out:  # arbitrary rotation, and clockwise half of the time
        r = rng.randrange(3)
        t[:] = t[r:] + t[:r]
        if rng.random() < 0.5:
            t.reverse()
    return out


@given(S.point_sets(), st.randoms(use_true_random=False), st.integers(0, 200))
def test_randomly_flipped_triangulations_canonicalize(points, rng, flips):
    tris = random_triangulation(points, rng, flips)
    if not tris:
        return
    assert_canonicalizes(points, np.array(tris, dtype=np.int64))


# --------------------------------------------------------------------------
# Invalid triangulations: a ValueError naming the fault.

GRID = S.grid(5, 5)  # point 12 = (2, 2) is the centre


def grid_triangles() -> list[list[int]]:
    return pmcdt.delaunay(np.array(GRID)).tolist()


def test_rejects_overlapping_triangles():
    tris = grid_triangles()
    with pytest.raises(ValueError, match="overlap"):
        pmcdt.canonicalize(GRID, tris + [tris[3]])


def test_rejects_a_triangle_given_twice_in_opposite_orientations():
    tris = grid_triangles()
    with pytest.raises(ValueError, match="overlap"):
        pmcdt.canonicalize(GRID, tris + [tris[3][::-1]])


def test_rejects_a_folded_non_convex_flip():
    # Flipping the diagonal of a non-convex quad gives one clockwise triangle;
    # canonicalize reorients clockwise input, so it must still see the overlap.
    pts = [(0, 0), (10, 0), (0, 10), (2, 2)]
    tris = [[0, 1, 3], [1, 2, 3], [2, 0, 3]]
    assert is_valid(pts, tris, record=False)
    folded = [[0, 1, 3], [1, 2, 0], [2, 0, 3]]  # (1, 2, 0) covers the two others
    assert not is_valid(pts, folded, record=False)
    with pytest.raises(ValueError, match="not a triangulation"):
        pmcdt.canonicalize(pts, folded)


def test_rejects_a_hole():
    tris = grid_triangles()
    k = next(i for i, t in enumerate(tris) if 12 in t)
    with pytest.raises(ValueError, match="hole") as info:
        pmcdt.canonicalize(GRID, tris[:k] + tris[k + 1:])
    a, b, c = tris[k]
    # The hole's rim is named: an edge of the missing triangle, seen from its neighbour.
    edges = [f"({u}, {v})" for u, v in ((a, b), (b, c), (c, a), (b, a), (c, b), (a, c))]
    assert any(e in str(info.value) for e in edges), str(info.value)


def test_rejects_a_missing_point():
    pts = S.uniform(40, 0, 1000, seed=9) + [(500, 500)]  # the last point is interior
    tris = pmcdt.delaunay(np.array(pts[:-1]))
    with pytest.raises(ValueError, match=r"point 40 is not a vertex"):
        pmcdt.canonicalize(pts, tris)


def test_rejects_a_degenerate_triangle():
    pts = [(0, 0), (1, 0), (2, 0), (1, 1)]
    with pytest.raises(ValueError, match=r"degenerate") as info:
        pmcdt.canonicalize(pts, [[0, 1, 3], [1, 2, 3], [0, 1, 2]])
    assert "2" in str(info.value)


@pytest.mark.parametrize("bad", [-1, 25, 1000])
def test_rejects_an_index_out_of_range(bad):
    tris = grid_triangles()
    tris[7][1] = bad
    with pytest.raises(ValueError, match=r"outside \[0, 25\)") as info:
        pmcdt.canonicalize(GRID, tris)
    assert "7" in str(info.value)


def test_rejects_triangles_of_another_point_set():
    # Right count, right points used, but a non-convex "hull": a notch is missing.
    pts = [(0, 0), (4, 0), (2, 1), (2, 4)]
    with pytest.raises(ValueError, match="not a triangulation"):
        pmcdt.canonicalize(pts, [[0, 2, 3], [2, 1, 3]])


@given(S.point_sets(), st.randoms(use_true_random=False),
       st.sampled_from(["drop", "duplicate", "replace", "swap-with-other"]))
def test_corrupted_triangulations_are_refused_exactly_when_invalid(points, rng, how):
    tris = random_triangulation(points, rng, rng.randrange(20))
    if len(tris) < 2:
        return
    n = len(points)
    k = rng.randrange(len(tris))
    if how == "drop":
        del tris[k]
    elif how == "duplicate":
        tris.append(list(tris[k]))
    elif how == "replace":
        tris[k][rng.randrange(3)] = rng.randrange(n)
    else:
        tris[k][rng.randrange(3)] = tris[rng.randrange(len(tris))][rng.randrange(3)]
    valid = is_valid(points, tris)
    event(f"{how}: {'valid' if valid else 'invalid'}")
    if valid:
        assert_canonicalizes(points, np.array(tris))
    else:
        with pytest.raises(ValueError, match="not a triangulation|outside"):
            pmcdt.canonicalize(points, np.array(tris))


# --------------------------------------------------------------------------
# Empty and flat input.


@pytest.mark.parametrize("points", [[], [[3, 4]], [[0, 0], [9, 9]], [[0, 0], [1, 1], [5, 5]]],
                         ids=["none", "one", "two", "collinear"])
def test_flat_input_with_no_triangles_gives_an_empty_result(points):
    got = pmcdt.canonicalize(points, np.zeros((0, 3), dtype=np.int32))
    assert got.shape == (0, 3) and got.dtype == np.int32


def test_triangles_on_collinear_points_are_degenerate():
    with pytest.raises(ValueError, match="degenerate"):
        pmcdt.canonicalize([[0, 0], [1, 1], [5, 5]], [[0, 1, 2]])


def test_empty_triangle_list_for_a_2d_point_set_is_refused():
    with pytest.raises(ValueError, match=r"point 0 is not a vertex"):
        pmcdt.canonicalize([[0, 0], [10, 0], [0, 10]], np.zeros((0, 3), dtype=np.int32))
