"""pmcdt.delaunay / delaunay_edges against the independent exact reference checker."""

from __future__ import annotations

import random

import numpy as np
import pytest
import strategies as S
from hypothesis import given
from hypothesis import strategies as st
from reference import check_delaunay, edge_list, triangle_set

import pmcdt


def triangulate(points: list[tuple[int, int]]) -> np.ndarray:
    """pmcdt.delaunay, with the output contract every caller relies on checked."""
    tri = pmcdt.delaunay(np.array(points, dtype=np.int64).reshape(-1, 2))
    assert tri.dtype == np.int32
    assert tri.ndim == 2 and tri.shape[1] == 3
    return tri


def assert_canonical(points: list[tuple[int, int]]) -> dict[str, int]:
    return check_delaunay(points, triangulate(points))


# --------------------------------------------------------------------------
# Property tests, one per degenerate family so each gets its own budget.


@given(S.grids())
def test_grids(points):
    assert_canonical(points)


@given(S.circles())
def test_pythagorean_circles(points):
    assert_canonical(points)


@given(S.hull_runs())
def test_collinear_runs_on_the_hull(points):
    assert_canonical(points)


@given(S.clusters())
def test_tiny_clusters(points):
    assert_canonical(points)


@given(S.extremes())
def test_extreme_coordinates(points):
    assert_canonical(points)


@given(S.small_box())
def test_small_box(points):
    assert_canonical(points)


@given(S.cadastres())
def test_cadastre_like_blocks(points):
    assert_canonical(points)


@given(S.anywhere())
def test_generic_points_anywhere(points):
    assert_canonical(points)


@given(S.point_sets())
def test_subsets_and_unions(points):
    assert_canonical(points)


@given(S.point_sets(), st.randoms(use_true_random=False))
def test_independent_of_input_order(points, rng):
    perm = list(range(len(points)))
    rng.shuffle(perm)
    base = triangulate(points)
    shuffled = triangulate([points[k] for k in perm])
    # Row k of the shuffled input is original point perm[k]: relabel back.
    relabelled = np.array(perm, dtype=np.int64)[shuffled] if len(shuffled) else shuffled
    assert triangle_set(relabelled) == triangle_set(base)


@given(S.point_sets())
def test_edges_are_the_sorted_unique_edges_of_the_triangles(points):
    arr = np.array(points, dtype=np.int64).reshape(-1, 2)
    edges = pmcdt.delaunay_edges(arr)
    assert edges.dtype == np.int32
    assert edges.ndim == 2 and edges.shape[1] == 2
    assert [tuple(e) for e in edges.tolist()] == edge_list(pmcdt.delaunay(arr))


# --------------------------------------------------------------------------
# Deterministic cases: the perturbation must actually be exercised.


@pytest.mark.parametrize("r", S.PYTHAGOREAN_RADII)
def test_whole_lattice_circle_is_decided_by_the_perturbation(r):
    pts = S.circle(r, r + 3, r + 7)
    report = assert_canonical(pts)
    # n points on one circle: all n - 3 interior edges are cocircular quads.
    assert report["cocircular_edges"] == len(pts) - 3


@pytest.mark.parametrize("offset", [0, S.MAX - 40])
def test_square_grid_every_diagonal_is_cocircular(offset):
    pts = S.grid(41, 41, ox=offset, oy=offset)
    report = assert_canonical(pts)
    assert report["cocircular_edges"] >= 40 * 40  # at least every cell's diagonal


def test_full_range_corners():
    pts = [(0, 0), (S.MAX, 0), (0, S.MAX), (S.MAX, S.MAX), (1 << 29, 1 << 29)]
    assert_canonical(pts)
    assert assert_canonical(pts[:4])["cocircular_edges"] == 1


# --------------------------------------------------------------------------
# Larger exact checks, kept cheap (a few seconds each).


def test_20k_uniform_random_points():
    report = assert_canonical(S.uniform(20_000, seed=20_000))
    assert report["n"] == 20_000


def test_150x150_shuffled_grid():
    pts = S.grid(150, 150, ox=12345, oy=S.MAX - 149)
    random.Random(150).shuffle(pts)
    report = assert_canonical(pts)
    assert report["h"] == 4 * 149
    assert report["cocircular_edges"] >= 149 * 149
