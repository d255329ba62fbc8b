"""The quantized input polygons kept packed (`PackedPolygons`) come back as they went in."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from pmcdt.planarmap.model import PackedPolygons


def _polygon(x: int, y: int, w: int, hole: bool, cw: bool):
    shell = [(x, y), (x + 3 * w, y), (x + 3 * w, y + 3 * w), (x, y + 3 * w)]
    holes = [[(x + w, y + w), (x + w, y + 2 * w), (x + 2 * w, y + 2 * w), (x + 2 * w, y + w)]]
    g = shapely.Polygon(shell[::-1] if cw else shell, holes if hole else None)
    return g


polygons = st.builds(_polygon, st.integers(0, 2**30 - 100), st.integers(0, 2**30 - 100),
                     st.integers(1, 30), st.booleans(), st.booleans())
geometries = st.one_of(polygons, st.lists(polygons, min_size=1, max_size=3).map(
    shapely.MultiPolygon), st.just(shapely.Polygon()))


def _same(a, b) -> bool:
    return shapely.to_wkb(a, flavor="iso") == shapely.to_wkb(b, flavor="iso")


@settings(max_examples=examples(100), deadline=None)
@given(st.lists(geometries, max_size=12), st.data())
def test_round_trip_and_subsets(geoms, data):
    arr = np.empty(len(geoms), dtype=object)
    arr[:] = geoms
    p = PackedPolygons(arr)
    assert len(p) == len(arr)
    back = np.asarray(p)
    assert all(_same(a, b) for a, b in zip(back, arr, strict=True))
    if len(arr):
        k = data.draw(st.integers(0, len(arr) - 1))
        assert _same(p[k], arr[k]) and _same(p[-1], arr[-1])
    rows = np.asarray(data.draw(st.lists(st.integers(0, max(len(arr) - 1, 0)),
                                         max_size=len(arr))) if len(arr) else [], dtype=np.int64)
    sub = p[rows]
    assert isinstance(sub, PackedPolygons) and len(sub) == len(rows)
    assert all(_same(a, b) for a, b in zip(np.asarray(sub), arr[rows], strict=True))
    mask = np.zeros(len(arr), dtype=bool)
    mask[::2] = True
    assert all(_same(a, b) for a, b in zip(np.asarray(p[mask]), arr[mask], strict=True))
    q = pickle.loads(pickle.dumps(p))
    assert np.array_equal(q.buffer, p.buffer) and np.array_equal(q.offsets, p.offsets)
    assert np.allclose(shapely.area(p), shapely.area(arr))


def test_missing_geometry_named():
    with pytest.raises(ValueError, match="missing geometry"):
        PackedPolygons(np.array([shapely.box(0, 0, 1, 1), None], dtype=object))


def test_z_kept():
    g = shapely.Polygon([(0, 0, 1), (1, 0, 2), (1, 1, 3), (0, 0, 1)])
    assert _same(np.asarray(PackedPolygons(np.array([g])))[0], g)
