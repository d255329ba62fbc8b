"""The decoded map's polygons: ring tracing, areas and GIS output, against plain references."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import MAX, examples

import pmcdt
from pmcdt.codec.decoded import _has_repeats, _twice_areas

coord = st.integers(0, MAX)
rings = st.lists(st.lists(st.tuples(coord, coord), min_size=0, max_size=12), min_size=1,
                 max_size=6)


def shoelace(ring) -> int:
    return sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1]))


@settings(max_examples=examples(200), deadline=None)
@given(rings=rings)
def test_twice_areas_are_exact_on_the_whole_grid(rings):
    # Products near 2^60 and sums that wrap in int64 on the way: the result must be exact.
    points = np.array([p for r in rings for p in r] or [(0, 0)], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rings])]).astype(np.int64)
    verts = np.arange(offsets[-1], dtype=np.int64)
    assert _twice_areas(points, verts, offsets).tolist() == [shoelace(r) for r in rings]


@settings(max_examples=examples(200), deadline=None)
@given(rings=st.lists(st.lists(st.integers(0, 9), max_size=8), min_size=1, max_size=5))
def test_has_repeats_matches_a_set_per_ring(rings):
    verts = np.array([v for r in rings for v in r], dtype=np.int64)
    ring_of = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    assert _has_repeats(verts, ring_of, len(rings)).tolist() == [len(set(r)) < len(r)
                                                                 for r in rings]


def test_hole_touching_its_shell_at_a_vertex_comes_back_as_shell_and_hole():
    # The traced boundary of such a feature is one walk through the touching vertex twice.
    shell = [(0, 0), (40, 0), (40, 40), (0, 40)]
    hole = [(20, 0), (25, 20), (15, 20)]  # touches the shell at (20, 0)
    outer = shapely.Polygon(shell, [hole])
    assert outer.is_valid
    inner = shapely.Polygon(hole)
    gdf = __import__("geopandas").GeoDataFrame({"name": ["outer", "inner"]},
                                               geometry=[outer, inner])
    d = pmcdt.decode(pmcdt.encode(gdf, precision=1))
    got = d.to_geodataframe()
    want = shapely.normalize(shapely.Polygon(shell, [hole]))
    g = got.loc[got["name"] == "outer", "geometry"].iloc[0]
    assert g.geom_type == "Polygon" and len(g.interiors) == 1
    assert shapely.equals(shapely.normalize(g), want)
    assert shapely.equals(got.loc[got["name"] == "inner", "geometry"].iloc[0], inner)
    # The GeoJSON says the same.
    fc = d.to_geojson()
    outer_json = next(f for f in fc["features"] if f["properties"]["name"] == "outer")
    assert outer_json["geometry"]["type"] == "Polygon"
    assert len(outer_json["geometry"]["coordinates"]) == 2


def test_geodataframe_and_geojson_agree_on_every_feature():
    gdf = __import__("geopandas").GeoDataFrame(
        {"k": [0, 1, 2]},
        geometry=[shapely.box(0, 0, 10, 10), shapely.box(10, 0, 20, 10),
                  shapely.MultiPolygon([shapely.box(30, 0, 35, 5), shapely.box(40, 0, 45, 5)])])
    d = pmcdt.decode(pmcdt.encode(gdf, precision=1))
    got = d.to_geodataframe()
    fc = d.to_geojson()
    for (_, row), f in zip(got.iterrows(), fc["features"]):
        assert shapely.equals(row.geometry, shapely.geometry.shape(f["geometry"]))
    assert got.geometry.iloc[2].geom_type == "MultiPolygon"
    assert got.geometry.iloc[0].geom_type == "Polygon"


def test_a_property_named_id_does_not_overwrite_the_feature_id():
    # Found using it: ids from the row index and a non-unique "id" column; the GeoDataFrame
    # showed the column's values where the feature ids should be.
    gpd = __import__("geopandas")
    boxes = [shapely.box(i, 0, i + 1, 1) for i in range(3)]
    g = gpd.GeoDataFrame({"id": [5, 5, 6], "feature_id": ["x", "y", "z"]}, geometry=boxes)
    got = pmcdt.decode(pmcdt.encode(g, precision=0.5)).to_geodataframe()
    assert got["feature_id_2"].tolist() == [0, 1, 2]
    assert got["id"].tolist() == [5, 5, 6] and got["feature_id"].tolist() == ["x", "y", "z"]
    # A unique "id" column is the feature id: one column.
    g = gpd.GeoDataFrame({"id": [5, 7, 6]}, geometry=boxes)
    got = pmcdt.decode(pmcdt.encode(g, precision=0.5)).to_geodataframe()
    assert list(got.columns) == ["id", "geometry"] and got["id"].tolist() == [5, 7, 6]
