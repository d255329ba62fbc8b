"""GeoParquet input: a round trip through geopandas' writer, the CRS rules, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import shapely

import pmcdt

gpd = pytest.importorskip("geopandas")
DATA = Path(__file__).resolve().parent / "data"


def test_geoparquet_round_trip_equals_the_gpkg_read(tmp_path):
    src = gpd.read_file(DATA / "real" / "sids2" / "sids2.shp")
    src.to_parquet(tmp_path / "m.parquet")
    src.to_file(tmp_path / "m.gpkg", driver="GPKG")
    a = pmcdt.read(tmp_path / "m.parquet")
    b = pmcdt.read(tmp_path / "m.gpkg")
    a.check()
    assert a.grid == b.grid and a.grid.crs == b.grid.crs
    assert a.n_features == b.n_features == len(src)
    assert all(shapely.equals(x, y) for x, y in zip(a.feature_polygons(), b.feature_polygons(),
                                                     strict=True))
    for c in src.columns.drop("geometry"):
        assert list(a.features.columns[c]) == list(src[c]), c
    # and the stream decodes to the same features
    d = pmcdt.decode(pmcdt.encode(tmp_path / "m.parquet"))
    assert len(d.features) == len(src)


def test_geoparquet_crs_rules(tmp_path):
    df = gpd.GeoDataFrame({"id": [1, 2]}, geometry=[shapely.box(0, 0, 1, 1),
                                                   shapely.box(1, 0, 2, 1)], crs="EPSG:28992")
    df.to_parquet(tmp_path / "rd.parquet")
    assert pmcdt.read(tmp_path / "rd.parquet").grid.crs == "EPSG:28992"
    # No "crs" member: OGC:CRS84 by the specification; null: unknown, and then the one CRS
    # rule of every reader applies (coordinates in lon/lat range: OGC:CRS84, with a note).
    table = pq.read_table(tmp_path / "rd.parquet")
    geo = json.loads(table.schema.metadata[b"geo"])
    for crs, want in (("absent", "OGC:CRS84"), (None, "OGC:CRS84")):
        col = dict(geo["columns"]["geometry"])
        col.pop("crs")
        if crs is None:
            col["crs"] = None
        meta = {**table.schema.metadata, b"geo": json.dumps({**geo, "columns": {
            "geometry": col}}).encode()}
        pq.write_table(table.replace_schema_metadata(meta), tmp_path / "x.parquet")
        m = pmcdt.read(tmp_path / "x.parquet")
        assert m.grid.crs == want
        assert (crs is None) == any("lon/lat range" in n for n in m.report.notes)


def test_parquet_without_geo_metadata_is_named(tmp_path):
    pq.write_table(pa.table({"a": [1, 2]}), tmp_path / "plain.parquet")
    with pytest.raises(ValueError, match="without GeoParquet 'geo' metadata"):
        pmcdt.read(tmp_path / "plain.parquet")


def test_geoparquet_bad_wkb_names_the_row(tmp_path):
    wkb = [shapely.box(0, 0, 1, 1).wkb, b"\x01\x03garbage"]
    geo = {"version": "1.0.0", "primary_column": "geometry",
           "columns": {"geometry": {"encoding": "WKB", "geometry_types": ["Polygon"]}}}
    t = pa.table({"geometry": pa.array(wkb, pa.binary()), "v": np.array([1, 2])})
    pq.write_table(t.replace_schema_metadata({b"geo": json.dumps(geo).encode()}),
                   tmp_path / "bad.parquet")
    with pytest.raises(ValueError, match="row 1 of column 'geometry' is not valid WKB"):
        pmcdt.read(tmp_path / "bad.parquet")
