"""Reading sources: formats, ids, CRS, grids, and the errors for bad inputs."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

import pmcdt
from pmcdt.planarmap import build_from_polygons

DATA = Path(__file__).resolve().parent / "data"
gpd = pytest.importorskip("geopandas")


def _frame(geoms, **cols):
    return gpd.GeoDataFrame(cols, geometry=list(geoms), crs="EPSG:3857")


SQUARES = [shapely.box(0, 0, 2, 2), shapely.box(2, 0, 4, 2), shapely.box(0, 2, 4, 3)]


@pytest.mark.parametrize("ext,driver", [("gpkg", "GPKG"), ("fgb", "FlatGeobuf"),
                                        ("geojson", "GeoJSON"), ("shp", "ESRI Shapefile")])
def test_gdal_formats_keep_attributes_crs_ids(tmp_path, ext, driver):
    df = _frame([shapely.box(0.5, 0, 2, 2), shapely.box(2, 0, 4.25, 2)],
                code=["a", "b"], pop=[10, 20])
    path = tmp_path / f"m.{ext}"
    df.to_file(path, driver=driver)
    m = pmcdt.read(path, id_field="code")
    m.check()
    # FlatGeobuf's spatial index may reorder the rows: compare by id.
    assert sorted(m.features.ids) == ["a", "b"]
    pop = dict(zip(m.features.ids, m.features.columns["pop"], strict=True))
    assert pop == {"a": 10, "b": 20}
    assert m.grid.crs == "EPSG:3857"
    assert m.grid.lossless and m.grid.scale == (0.25, 0.25)  # common binary step
    back = dict(zip(m.features.ids, m.feature_polygons(crs=True), strict=True))
    assert shapely.equals(back["a"], df.geometry[0]) and shapely.equals(back["b"], df.geometry[1])


def test_geodataframe_and_default_ids():
    m = pmcdt.read(_frame(SQUARES, id=[7, 8, 9], name=["x", "y", "z"]))
    assert list(m.features.ids) == [7, 8, 9] and m.features.id_source == "column 'id'"
    m.check()
    # A non-unique id column is not used by default: the row index is.
    m = pmcdt.read(_frame(SQUARES, id=[1, 1, 2]))
    assert list(m.features.ids) == [0, 1, 2]
    assert any("not used as feature id" in n for n in m.report.notes)


def test_duplicate_ids_named():
    with pytest.raises(ValueError, match="duplicate ids 1"):
        pmcdt.read(_frame(SQUARES, code=[1, 1, 2]), id_field="code")
    with pytest.raises(ValueError, match="not a column"):
        pmcdt.read(_frame(SQUARES, code=[1, 2, 3]), id_field="nope")


def test_empty_layer(tmp_path):
    path = tmp_path / "empty.gpkg"
    _frame([shapely.box(0, 0, 1, 1)], id=[1]).iloc[:0].to_file(path, driver="GPKG")
    with pytest.raises(ValueError, match="empty layer"):
        pmcdt.read(path)


def test_point_layer_and_empty_geometry():
    df = _frame([shapely.box(0, 0, 1, 1), shapely.Point(5, 5)], id=["ok", "pt"])
    # Nothing lost by default: the row stays, with an empty geometry and a warning naming it.
    with pytest.warns(UserWarning, match="feature 'pt' is a Point.*kept with an empty geometry"):
        m = pmcdt.read(df)
    assert list(m.features.ids) == ["ok", "pt"] and m.feature_polygons()[1].is_empty
    assert [d.feature for d in m.report.emptied] == ["pt"] and not m.report.dropped
    m.check()
    with pytest.raises(ValueError, match="feature 'pt' is a Point, not a polygon"):
        pmcdt.read(df, on_error="raise")
    with pytest.warns(UserWarning, match="feature 'pt' is a Point"):
        m = pmcdt.read(df, on_error="warn")
    assert [d.feature for d in m.report.dropped] == ["pt"] and list(m.features.ids) == ["ok"]
    df = _frame([shapely.box(0, 0, 1, 1), shapely.Polygon()], id=["ok", "void"])
    with pytest.raises(ValueError, match="feature 'void' has an empty geometry"):
        pmcdt.read(df, on_error="raise")
    with pytest.raises(ValueError, match="no polygon features.*is a Point"):
        pmcdt.read(_frame([shapely.Point(0, 0)], id=[1]), on_error="warn")


def test_collapsing_feature():
    polys = [shapely.box(0, 0, 100, 100), shapely.box(100, 0, 100.2, 0.3)]
    with pytest.raises(ValueError, match="feature 'tiny' collapses on the grid"):
        build_from_polygons(polys, ids=["big", "tiny"], precision=1.0, on_error="raise")
    with pytest.warns(UserWarning, match="'tiny' collapses"):
        m = build_from_polygons(polys, ids=["big", "tiny"], precision=1.0, on_error="warn")
    assert m.report.dropped[0].feature == "tiny"
    assert m.grid.method == "precision" and not m.grid.lossless
    with pytest.warns(UserWarning, match="'tiny' collapses.*kept with an empty geometry"):
        m = build_from_polygons(polys, ids=["big", "tiny"], precision=1.0)
    assert list(m.features.ids) == ["big", "tiny"] and m.report.emptied[0].feature == "tiny"


def test_feature_kept_empty_travels_in_the_stream_with_its_attributes():
    df = _frame([shapely.box(0, 0, 4, 4), shapely.box(8, 0, 8.2, 0.2)], id=["a", "speck"],
                name=["A", "S"])
    with pytest.warns(UserWarning, match="'speck' collapses"):
        d = pmcdt.decode(pmcdt.encode(df, precision=1.0))
    gdf = d.to_geodataframe()
    assert list(gdf["id"]) == ["a", "speck"] and list(gdf["name"]) == ["A", "S"]
    assert gdf.geometry.iloc[1].is_empty and gdf.geometry.iloc[0].area == 16


def test_overlap_rules_and_gaps():
    a, b = shapely.box(0, 0, 10, 10), shapely.box(5, 0, 20, 10)   # overlap 5 x 10
    c = shapely.Polygon([(0, 10), (20, 10), (20, 20), (0, 20)], [[(2, 12), (4, 12), (4, 14)]])
    for rule, winner in [("first", 0), ("last", 1), ("largest", 1), ("smallest", 0)]:
        m = build_from_polygons([a, b, c], overlap_rule=rule)
        m.check()
        area = shapely.area(m.feature_polygons())
        assert area[0] == (100 if winner == 0 else 50)
        assert area[1] == (150 if winner == 1 else 100)
        assert len(m.report.overlaps) == 1 and m.report.overlaps[0].features == (0, 1)
        assert m.report.overlaps[0].winner == winner and m.report.overlap_area == 50
        # The hole of c is a gap face with feature -1, next to c only.
        assert len(m.report.gaps) == 1 and m.report.gaps[0].neighbours == (2,)
        assert m.report.gap_area == 2.0 and (m.face_feature == -1).sum() == 1
    with pytest.raises(ValueError, match="overlap_rule='error'"):
        build_from_polygons([a, b], overlap_rule="error")
    with pytest.raises(ValueError, match="unknown overlap_rule"):
        build_from_polygons([a, b], overlap_rule="bogus")


def test_swallowed_feature_not_silent():
    big, small = shapely.box(0, 0, 10, 10), shapely.box(2, 2, 4, 4)
    # A feature entirely inside another is an enclave drawn on top: it wins its area.
    m = build_from_polygons([big, small])
    m.check()
    assert shapely.area(m.feature_polygons()).tolist() == [96.0, 4.0]
    assert m.report.overlaps[0].winner == 1
    # A duplicate still gets nothing under 'first': kept as an empty row, or an error.
    with pytest.warns(UserWarning, match="1 is entirely covered.*kept with an empty geometry"):
        m = build_from_polygons([big, big])
    assert m.n_features == 2 and m.feature_polygons()[1].is_empty
    with pytest.raises(ValueError, match="entirely covered"):
        build_from_polygons([big, big], on_error="raise")


def test_half_cell_triangle_lost_in_snap_rounding_is_named_as_such():
    """countries-10m's Coral Sea Islands and Bajo Nuevo Bank: triangles of half a cell, covered
    by nothing, that snap rounding (needed elsewhere in the map) routes through their own hot
    pixels.  They used to be reported as covered by other features."""
    crossing = [shapely.Polygon([(0, 0), (7, 0), (0, 3)]), shapely.Polygon([(0, 2), (6, 1),
                                                                             (6, 3)])]
    tiny = shapely.Polygon([(21, 10), (20, 11), (21, 11)])
    with pytest.warns(UserWarning, match="2 vanishes in snap rounding.*precision=.*kept"):
        m = build_from_polygons([*crossing, tiny], precision=1.0)
    assert m.report.noding == "snap rounding" and m.n_features == 3
    assert m.feature_polygons()[2].is_empty and m.report.emptied[0].feature == 2
    # On a grid twice as fine it keeps its area.
    m = build_from_polygons([*crossing, tiny], precision=0.5)
    assert shapely.area(m.feature_polygons()[2]) == 2.0 and not m.report.emptied


def test_grid_options():
    polys = [shapely.box(0.1, 0.2, 1.3, 2.5), shapely.box(1.3, 0.2, 2.0, 2.5)]
    m = build_from_polygons(polys)
    assert m.grid.method == "decimal" and m.grid.lossless and m.grid.scale == (0.1, 0.1)
    m = build_from_polygons(polys, bits=12)
    assert m.grid.method == "bits" and np.ptp(m.points, axis=0).max() < 2**12
    with pytest.raises(ValueError, match="precision or bits"):
        build_from_polygons(polys, bits=12, precision=0.1)
    with pytest.raises(ValueError, match="needs [0-9]+ bits"):
        build_from_polygons(polys, precision=1e-12)
    with pytest.raises(ValueError, match="bits must be"):
        build_from_polygons(polys, bits=31)
    # Irrational coordinates: the finest power-of-two grid, 29 bits of extent.
    rng = np.random.default_rng(1)
    x = np.sort(rng.random(3)) * np.pi
    m = build_from_polygons([shapely.box(x[0], 0, x[1], 1), shapely.box(x[1], 0, x[2], 1)])
    assert m.grid.method == "finest" and not m.grid.lossless
    assert 2**28 <= np.ptp(m.points, axis=0).max() < 2**29
def test_topojson_objects(tmp_path):
    path = DATA / "real/counties-10m.json"
    with pytest.raises(ValueError, match="no TopoJSON object 'nope'.*counties"):
        pmcdt.read(path, layer="nope")
    with pytest.raises(ValueError, match="3 TopoJSON objects"):
        pmcdt.read(path)
    m = pmcdt.read(DATA / "real/states-10m.json", layer="states", crs="EPSG:4326")
    assert m.grid.crs == "EPSG:4326" and m.features.id_source == "TopoJSON id"
    topo = json.loads((DATA / "real/states-10m.json").read_text())
    assert set(m.features.ids) == {g["id"] for g in topo["objects"]["states"]["geometries"]}
    # Requantizing a topology is allowed, and then not lossless.
    m2 = pmcdt.read(DATA / "real/states-10m.json", layer="states", bits=16)
    assert m2.grid.method == "bits" and not m2.grid.lossless
    # A topology of points is rejected naming the feature.
    pts = {"type": "Topology", "arcs": [], "objects": {"p": {"type": "GeometryCollection",
           "geometries": [{"type": "Point", "coordinates": [1, 2], "id": "x"}]}}}
    (tmp_path / "p.json").write_text(json.dumps(pts))
    with pytest.raises(ValueError, match="feature 'x' is a MultiPoint"):
        pmcdt.read(tmp_path / "p.json")
def test_unknown_gdal_layer_and_missing_file():
    with pytest.raises(ValueError, match="no layer 'nope'"):
        pmcdt.read(DATA / "real/sids2/sids2.shp", layer="nope")
    with pytest.raises(ValueError, match="no such file"):
        pmcdt.read(DATA / "real/does-not-exist.gpkg")


def test_check_catches_corruption():
    m = build_from_polygons(SQUARES)
    m.check()
    bad = build_from_polygons(SQUARES)
    bad.segment_faces = bad.segment_faces[:, ::-1].copy()
    with pytest.raises(ValueError, match="disagree|inconsistent"):
        bad.check()
    bad = build_from_polygons(SQUARES)
    bad.points = bad.points.copy()
    bad.points[0] += [0, 1]  # moves a vertex onto/into another segment's way
    with pytest.raises(ValueError):
        bad.check()
    # A crossing segment pair is found exactly.
    from pmcdt.planarmap.validate import orient
    a, b, c = np.array([0, 0]), np.array([2**30 - 1, 2**30 - 2]), np.array([2**29, 2**29 - 1])
    assert orient(a, b, c) != 0 and orient(a, a + (b - a), a) == 0


def test_report_text():
    m = build_from_polygons(SQUARES)
    text = str(m.report)
    assert "gaps: 0" in text and "overlaps: 0" in text and "grid integer" in text
    d = m.report.to_dict()
    assert d["noded_vertices"] == 8 and d["gap_area"] == 0 and json.dumps(d, default=str)


# ---- malformed TopoJSON: the whole document validated first, the object and geometry named

_SQUARE = [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]]


def _topo(arcs=None, geoms=None, transform=None) -> dict:
    t = {"type": "Topology", "arcs": _SQUARE if arcs is None else arcs,
         "objects": {"o": {"type": "GeometryCollection", "geometries": geoms if geoms is not None
                           else [{"type": "Polygon", "arcs": [[0]], "id": "a"}]}}}
    if transform is not None:
        t["transform"] = transform
    return t


_POLY = [{"type": "Polygon", "arcs": [[0]], "id": "a"}]
MALFORMED_TOPOJSON = {
    "arc_index_out_of_range": (_topo(geoms=[{"type": "Polygon", "arcs": [[5]], "id": "a"}]),
                               "geometry 0 (id 'a'): arc index 5 is out of range"),
    "arc_index_negative_out_of_range": (_topo(geoms=[{"type": "Polygon", "arcs": [[-2]]}]),
                                        "geometry 0: arc index -2 is out of range"),
    "arc_index_string": (_topo(geoms=[{"type": "Polygon", "arcs": [["0"]]}]),
                         "arc index '0' is not an integer"),
    "arc_index_float": (_topo(geoms=[{"type": "Polygon", "arcs": [[0.0]]}]),
                        "arc index 0.0 is not an integer"),
    "arc_index_bool": (_topo(geoms=[{"type": "Polygon", "arcs": [[True]]}]),
                       "arc index True is not an integer"),
    "coordinates_2_70": (_topo(arcs=[[[0, 0], [2**70, 0], [0, 10], [0, 0]]]),
                         "arc 0 holds a coordinate beyond"),
    "coordinates_1e300": (_topo(arcs=[[[0, 0], [1e300, 0], [0, 10], [0, 0]]]),
                          "arc 0 holds a coordinate beyond"),
    "quantized_delta_sum_beyond_2_53": (_topo(arcs=[[[2**52, 0], [2**52, 0], [1, 1]]],
                                              transform={"scale": [1, 1], "translate": [0, 0]}),
                                        "arc 0 holds a coordinate beyond"),
    "quantized_position_not_an_integer": (
        _topo(arcs=[[[0, 0], [0.5, 0], [0, 1]]], transform={"scale": [1, 1],
                                                             "translate": [0, 0]}),
        "not an integer"),
    "arc_position_a_string": (_topo(arcs=[[[0, 0], ["1", 0], [0, 1]]]),
                              "arc 0 must hold positions of two or more numbers"),
    "transform_scale_null": (_topo(transform={"scale": None, "translate": [0, 0]}),
                             "transform scale must be two finite numbers"),
    "transform_scale_zero": (_topo(transform={"scale": [0, 1], "translate": [0, 0]}),
                             "transform scale [0, 1] has a zero"),
    "transform_translate_short": (_topo(transform={"scale": [1, 1], "translate": [0]}),
                                  "transform translate must be two finite numbers"),
    "arcs_a_number": (_topo(arcs=5), "'arcs' must be a list"),
    "geometry_arcs_a_number": (_topo(geoms=[{"type": "Polygon", "arcs": 5}]),
                               "geometry 0: arcs must be lists nested 2 deep"),
    "geometry_not_an_object": (_topo(geoms=[7]), "geometry 0: a geometry must be an object"),
    "geometry_type_unknown": (_topo(geoms=[{"type": "Blob"}]), "'Blob' is not supported"),
    "properties_a_list": (_topo(geoms=[{"type": "Polygon", "arcs": [[0]], "properties": [1]}]),
                          "properties must be an object"),
    "point_coordinate_a_string": (_topo(geoms=[{"type": "Point", "coordinates": ["x", 1]}]),
                                  "coordinate 'x' is not a finite number"),
    "collections_nested_100_deep": (_topo(geoms=[json.loads(
        '{"type": "GeometryCollection", "geometries": [' * 100 + "]}" * 100)]),
        "nested more than 32 deep"),
    "objects_missing": ({"type": "Topology", "arcs": []}, "'objects' must be an object"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED_TOPOJSON))
def test_malformed_topojson_is_named(tmp_path, name):
    doc, message = MALFORMED_TOPOJSON[name]
    path = tmp_path / f"{name}.topojson"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError) as err:
        pmcdt.read(path)
    assert str(err.value).startswith(f"{path}: TopoJSON"), str(err.value)
    assert message in str(err.value)


@pytest.mark.parametrize("text, message", [
    ('{"type": "Topology", "arcs": [[[0, NaN], [1, 1]]], "objects": {}}', "NaN is not JSON"),
    ('{"type": "Topology", "arcs": ' + "[" * 100_000 + "]" * 100_000 + ', "objects": {}}',
     "nested too deep"),
    ('{"type": "Topology", "arcs": [', "not valid JSON"),
])
def test_topojson_that_is_not_json_is_named(tmp_path, text, message):
    path = tmp_path / "bad.topojson"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        pmcdt.read(path)


def test_geojson_ring_of_two_points_names_the_feature(tmp_path):
    path = tmp_path / "ring2.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {
            "type": "Polygon", "coordinates": [[[0, 0], [1, 1]]]}}]}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GDAL's own about the ring
        with pytest.raises(ValueError, match=r"feature 0 \(fid 0\)"):
            pmcdt.read(path)


def test_csv_without_geometry_is_named(tmp_path):
    path = tmp_path / "table.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="has no geometry"):
        pmcdt.read(path)
