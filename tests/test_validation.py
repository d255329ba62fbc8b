"""Bad input to the geometry API: clear ValueErrors naming the offending rows; empty results."""

from __future__ import annotations

import re

import numpy as np
import pytest
import strategies as S
from hypothesis import given
from hypothesis import strategies as st

import pmcdt

L = 1 << 30

# Every entry point that takes points, with a valid triangle list for canonicalize.
ENTRY_POINTS = {
    "delaunay": pmcdt.delaunay,
    "delaunay_edges": pmcdt.delaunay_edges,
    "canonicalize": lambda p: pmcdt.canonicalize(p, np.zeros((0, 3), dtype=np.int32)),
}


def names(message: str, *rows: int) -> bool:
    """True when every row number appears in the message as a whole number."""
    return all(re.search(rf"(?<![\d.]){r}(?![\d.])", message) for r in rows)


def base_points(n: int = 12) -> np.ndarray:
    """Distinct valid points whose coordinates (>= 1000) cannot be mistaken for row numbers."""
    return np.array(S.uniform(n, 1000, 1_000_000, seed=n), dtype=np.int64)


@pytest.fixture(params=sorted(ENTRY_POINTS))
def entry(request):
    return ENTRY_POINTS[request.param]


# --------------------------------------------------------------------------
# Duplicates.


@given(st.integers(4, 40), st.data())
def test_duplicate_points_name_both_indices(n, data):
    pts = base_points(n)
    i, j = sorted(data.draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2,
                                     unique=True)))
    pts[j] = pts[i]
    for f in ENTRY_POINTS.values():
        with pytest.raises(ValueError, match="duplicate") as info:
            f(pts)
        assert names(str(info.value), i, j), str(info.value)


@pytest.mark.parametrize("points, pair", [
    ([[1, 1], [1, 1]], (0, 1)),
    ([[0, 0], [1, 1], [2, 2], [1, 1]], (1, 3)),
], ids=["two-points", "collinear"])
def test_duplicates_are_refused_even_when_the_result_would_be_empty(entry, points, pair):
    with pytest.raises(ValueError, match=rf"duplicate points: {pair[0]} and {pair[1]}"):
        entry(points)


def test_duplicate_points_at_the_top_of_the_range():
    pts = np.array([[L - 1, L - 1], [0, 0], [5, 9], [L - 1, L - 1]])
    with pytest.raises(ValueError, match=r"duplicate points: 0 and 3"):
        pmcdt.delaunay(pts)


# --------------------------------------------------------------------------
# Coordinates out of range, non-integers, NaN and infinities.


@pytest.mark.parametrize("value", [-1, -(1 << 31), L, L + 12345, (1 << 62)])
@pytest.mark.parametrize("column", [0, 1])
def test_out_of_range_coordinates_name_the_rows(entry, value, column):
    pts = base_points()
    pts[[3, 7], column] = value
    with pytest.raises(ValueError, match=r"outside \[0, 2\*\*30\)") as info:
        entry(pts)
    assert names(str(info.value), 3, 7)


def test_the_range_is_half_open():
    pmcdt.delaunay([[0, 0], [L - 1, 0], [0, L - 1]])  # the extremes are valid
    with pytest.raises(ValueError, match="rows 1"):
        pmcdt.delaunay([[0, 0], [L, 0], [0, L - 1]])


def test_many_bad_rows_are_summarised():
    pts = base_points(20)
    pts[2:14, 0] = -5
    with pytest.raises(ValueError, match="outside") as info:
        pmcdt.delaunay(pts)
    assert names(str(info.value), 2, 3) and "more" in str(info.value)


@pytest.mark.parametrize("dtype", [np.int8, np.int16, np.int32, np.uint16, np.uint32, np.uint64])
def test_other_integer_dtypes_are_accepted(dtype):
    pts = np.array([[0, 0], [3, 0], [0, 3], [3, 3], [1, 2]], dtype=dtype)
    assert len(pmcdt.delaunay(pts)) == 2 * 5 - 4 - 2


def test_array_layouts_give_the_same_triangles():
    base = np.array(S.grid(9, 7, 3, 2, 100, 200), dtype=np.int64)
    expected = pmcdt.delaunay(base).tolist()
    fortran = np.asfortranarray(base)
    big_endian = base.astype(">i4")
    strided = np.repeat(base, 2, axis=0)[::2]
    readonly = base.copy()
    readonly.setflags(write=False)
    for layout in (fortran, big_endian, strided, readonly, base.astype(np.int32)):
        assert pmcdt.delaunay(layout).tolist() == expected
    assert pmcdt.delaunay(base.T.copy().T).tolist() == expected


def test_integral_floats_are_accepted():
    pts = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0]]
    assert pmcdt.delaunay(pts).tolist() == pmcdt.delaunay(np.array(pts, dtype=int)).tolist()


@pytest.mark.parametrize("value", [0.5, 1e-9, 1000.25, L - 0.5])
def test_non_integer_floats_name_the_rows(entry, value):
    pts = base_points().astype(np.float64)
    pts[5, 1] = value
    with pytest.raises(ValueError, match="non-integer") as info:
        entry(pts)
    assert names(str(info.value), 5)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_nan_and_infinity_name_the_rows(entry, value):
    pts = base_points().astype(np.float64)
    pts[[4, 9], [0, 1]] = value
    with pytest.raises(ValueError, match="NaN or infinite") as info:
        entry(pts)
    assert names(str(info.value), 4, 9)


def test_float_values_too_large_for_the_grid():
    pts = base_points().astype(np.float64)
    pts[6, 0] = 1e300
    with pytest.raises(ValueError, match="outside") as info:
        pmcdt.delaunay(pts)
    assert names(str(info.value), 6)


# --------------------------------------------------------------------------
# Shapes and dtypes.


@pytest.mark.parametrize("shape", [(5, 3), (5, 1), (10,), (2, 2, 2), (1, 5, 2)])
def test_wrong_shape(entry, shape):
    with pytest.raises(ValueError, match="shape"):
        entry(np.ones(shape, dtype=np.int64))


@pytest.mark.parametrize("points", [
    np.array([["1", "2"], ["3", "4"], ["5", "0"]]),
    np.array([[True, False], [False, True], [True, True]]),
    np.array([[1 + 2j, 0], [0, 1], [1, 0]]),
    np.array([[2**70, 0], [0, 1], [1, 0]], dtype=object),
    [["a", "b"], ["c", "d"], ["e", "f"]],
], ids=["str", "bool", "complex", "object", "list-of-str"])
def test_wrong_dtype(entry, points):
    with pytest.raises(ValueError, match="dtype"):
        entry(points)


@pytest.mark.parametrize("triangles", [
    np.array([[0.0, 1.0, 2.0]]), np.array([[0, 1]]), np.array([[True, False, True]]),
], ids=["float", "shape", "bool"])
def test_canonicalize_rejects_bad_triangle_arrays(triangles):
    with pytest.raises(ValueError, match="triangles"):
        pmcdt.canonicalize([[0, 0], [1, 0], [0, 1]], triangles)


# --------------------------------------------------------------------------
# Degenerate but valid input: empty results with the right shape and dtype.


def assert_empty(points):
    tri = pmcdt.delaunay(points)
    edges = pmcdt.delaunay_edges(points)
    assert tri.shape == (0, 3) and tri.dtype == np.int32
    assert edges.shape == (0, 2) and edges.dtype == np.int32


@pytest.mark.parametrize("points", [
    [], np.empty((0, 2), dtype=np.int64), [[5, 5]], [[0, 0], [L - 1, L - 1]],
], ids=["list", "array", "one", "two"])
def test_fewer_than_three_points(points):
    assert_empty(points)


@given(st.integers(3, 60), st.tuples(st.integers(-50, 50), st.integers(-50, 50)),
       st.data())
def test_all_collinear(n, direction, data):
    dx, dy = direction
    if (dx, dy) == (0, 0):
        dx = 1
    steps = data.draw(st.lists(st.integers(0, 2000), min_size=n, max_size=n, unique=True))
    ox = data.draw(st.integers(50 * 2000, L - 1 - 50 * 2000))
    oy = data.draw(st.integers(50 * 2000, L - 1 - 50 * 2000))
    assert_empty([[ox + k * dx, oy + k * dy] for k in steps])


def test_collinear_at_the_extremes():
    assert_empty([[k, L - 1 - k] for k in (0, 1, 2, 3, L - 4, L - 3, L - 1)])


def test_three_points_make_one_counter_clockwise_triangle():
    tri = pmcdt.delaunay([[0, 0], [0, 1], [1, 0]])  # given clockwise
    assert tri.shape == (1, 3)
    a, b, c = np.array([[0, 0], [0, 1], [1, 0]])[tri[0]]
    assert (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0
