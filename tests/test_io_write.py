"""`pmcdt.io.write.write_map` (GDAL alone) writes the file the GeoDataFrame path writes.

For every map and driver the file `write_map` writes, read back with pyogrio, has the same
columns, field types, values, geometries and CRS as the one ``to_geodataframe().to_file``
writes; where that path loses something (bytes as ``b'...'`` text, dates as text, booleans
with nulls as text, integers beyond int64 refused), `write_map` keeps it, checked against
the decoded values themselves.
"""

from __future__ import annotations

import datetime as dt
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely

import pmcdt
from pmcdt.io.write import DRIVERS, driver_for, typed_field, write_map

gpd = pytest.importorskip("geopandas")
pyogrio = pytest.importorskip("pyogrio")
pyproj = pytest.importorskip("pyproj")

DATA = Path(__file__).resolve().parent / "data"
MAPS = {"nested": DATA / "synthetic" / "nested.geojson",
        "columbus": DATA / "real" / "columbus" / "columbus.shp",
        "mexicojoin": DATA / "real" / "mexicojoin" / "mexicojoin.shp",
        "countries": DATA / "real" / "countries-110m.json"}
SUFFIX = {"GPKG": ".gpkg", "GeoJSON": ".geojson", "FlatGeobuf": ".fgb",
          "ESRI Shapefile": ".shp"}
BIG = 2**63 + 5  # beyond int64: the GeoDataFrame path cannot write it


def typed_frame() -> gpd.GeoDataFrame:
    """Boxes with a column of every type, nulls in each, and one box collapsed away."""
    n = 5
    boxes = [shapely.box(i, 0, i + 1, 1) for i in range(n)]
    return gpd.GeoDataFrame({
        "name": ["a", None, "ü", "", "e"],
        "small": [1, 2, 3, 4, 5],
        "f": [1.5, np.nan, np.inf, -np.inf, 0.0],
        "big": np.array([2**53 + 1, -(2**53 + 1), 3, 2**62, 0], dtype=np.int64),
        "flag": [True, False, True, False, True],
        "when": pd.to_datetime(["2020-01-02", None, "1999-12-31 23:59:59", "2024-02-29",
                                "2000-01-01T12:00:00.250"], format="ISO8601"),
        "tz": pd.to_datetime(["2020-01-02T03:04:05+02:00"] * n),
        "mixed": [1, "a", 2.5, None, True],
        "none": [None] * n,
        # the columns the GeoDataFrame path loses or refuses
        "day": [dt.date(2020, 1, 2), None, dt.date(1900, 1, 1), dt.date(2024, 2, 29), None],
        "raw": [b"\x00\xff", b"", None, b"ab", b"z"],
        "maybe": [True, None, False, True, None],
        "huge": np.array([BIG, 0, 1, 2, 3], dtype=np.uint64),
    }, geometry=boxes)


KEPT = {"day", "raw", "maybe", "huge"}


@pytest.fixture(scope="module")
def decoded() -> dict:
    out = {name: pmcdt.decode(pmcdt.encode(path, layer="countries" if name == "countries"
                                           else None)) for name, path in MAPS.items()}
    out["typed"] = pmcdt.decode(pmcdt.encode(typed_frame(), precision=0.5))
    return out


def read_back(path: Path) -> tuple[dict, dict, np.ndarray]:
    """Columns by name, the layer's metadata and the geometries of a file."""
    meta, _, wkb, fields = pyogrio.raw.read(path)
    return dict(zip(meta["fields"].tolist(), fields)), meta, shapely.from_wkb(wkb)


def geopandas_file(dm, path: Path, driver: str, drop=()) -> None:
    gdf = dm.to_geodataframe().drop(columns=list(drop))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gdf.to_file(path, driver=driver)


def write(dm, path: Path, driver: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GDAL's own notes (Shapefile datetimes as text)
        assert write_map(dm, path, driver) == len(dm.features)


def same_values(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype.kind in "fM":
        return np.array_equal(a, b, equal_nan=True)
    return a.tolist() == b.tolist()


@pytest.mark.parametrize("driver", list(SUFFIX))
@pytest.mark.parametrize("name", [*MAPS, "typed"])
def test_write_map_writes_what_the_geodataframe_path_writes(decoded, tmp_path, name, driver):
    dm = decoded[name]
    ours, ref = tmp_path / f"ours{SUFFIX[driver]}", tmp_path / f"ref{SUFFIX[driver]}"
    write(dm, ours, driver)
    key, columns = dm.columns()
    kept = KEPT & set(columns)
    geopandas_file(dm, ref, driver, drop=kept)
    got, meta, geoms = read_back(ours)
    want, ref_meta, ref_geoms = read_back(ref)
    assert [c for c in got if c not in kept] == list(want) and list(want)[0] == key
    assert meta["geometry_type"] == ref_meta["geometry_type"]
    assert (meta["crs"] is None) == (ref_meta["crs"] is None)
    if meta["crs"] is not None:  # GDAL spells a CRS given as WKT2 or WKT1 apart: same CRS
        assert pyproj.CRS(meta["crs"]) == pyproj.CRS(ref_meta["crs"])
    for c in want:
        assert got[c].dtype == want[c].dtype, c
        assert same_values(got[c], want[c]), c
    assert len(geoms) == len(dm.features)
    assert all(shapely.equals_exact(geoms, ref_geoms, tolerance=0) | (
        shapely.is_empty(geoms) & shapely.is_empty(ref_geoms))), name
    # Rows come in the file's order (FlatGeobuf sorts by its index): match them by id.
    order = np.argsort(got[key], kind="stable")
    expect = dm.geometries()[np.argsort(np.asarray(columns[key]), kind="stable")]
    got_geoms, solid = geoms[order], ~shapely.is_empty(expect)
    assert (shapely.is_empty(got_geoms) == ~solid).all()
    close = shapely.equals(got_geoms[solid], expect[solid])  # GeoJSON: 15 digits per number
    far = shapely.hausdorff_distance(got_geoms[solid][~close], expect[solid][~close])
    assert (far <= 1e-9 * max(1.0, *np.abs(shapely.total_bounds(expect)))).all()
    if name == "typed":
        kept_columns_come_back(got, columns, order, driver)


def kept_columns_come_back(got: dict, columns: dict, order: np.ndarray, driver: str) -> None:
    """What the GeoDataFrame path loses, `write_map` keeps (Shapefile has no empty text)."""
    rows = np.argsort(np.asarray(columns["id"]), kind="stable")

    def ours(c):
        return got[c][order].tolist()

    def src(c):
        return [columns[c][k] for k in rows.tolist()]

    empty = None if driver == "ESRI Shapefile" else ""
    assert ours("raw") == [None if v is None else (v or empty) for v in src("raw")]
    assert ours("huge") == [str(int(v)) for v in src("huge")]
    days = [None if v is None else dt.date.fromisoformat(v) for v in src("day")]
    got_days = [None if v != v else v for v in got["day"][order].astype("datetime64[D]")
                .astype(object).tolist()]
    assert got_days == days
    maybe = got["maybe"][order]
    assert [None if v != v else bool(v) for v in maybe.tolist()] == src("maybe")


@pytest.mark.parametrize("driver", list(SUFFIX))
def test_a_feature_without_area_keeps_its_row(tmp_path, driver):
    """A feature another covers entirely keeps its row and id, with an empty geometry.

    Found on counties-10m (a county collapsed on the grid): the GeoDataFrame path stopped on
    FlatGeobuf, whose spatial index refuses an empty geometry."""
    frame = gpd.GeoDataFrame({"n": [1, 2, 3]}, geometry=[
        shapely.box(0, 0, 10, 10), shapely.box(0, 0, 10, 10), shapely.box(20, 0, 30, 10)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the warning that feature 1 gets no area
        dm = pmcdt.decode(pmcdt.encode(frame, precision=1.0))
    empty = shapely.is_empty(dm.geometries())
    assert empty.sum() == 1, "the input no longer gives a feature without area"
    path = tmp_path / f"e{SUFFIX[driver]}"
    write(dm, path, driver)
    got, _, geoms = read_back(path)
    assert sorted(got["n"].tolist()) == [1, 2, 3]
    lost = got["n"][shapely.is_missing(geoms) | shapely.is_empty(geoms)].tolist()
    assert lost == [dm.columns()[1]["n"][int(np.flatnonzero(empty)[0])]]


def test_typed_field_kinds():
    vals, mask, tz = typed_field(["2020-01-02T03:04:05+02:00", None, "2020-01-02T00:00:00Z"],
                                 "datetime")
    assert vals.dtype == np.dtype("datetime64[us]") and np.isnat(vals[1]) and mask is None
    assert tz.tolist() == [108, 0, 100]
    vals, mask, _ = typed_field(["9223372036854775808", None], "int")
    assert vals.tolist() == ["9223372036854775808", None] and mask.tolist() == [False, True]
    vals, mask, _ = typed_field([1, None, 3])
    assert vals.dtype == np.float64 and np.isnan(vals[1])


def test_driver_for_knows_every_suffix():
    assert {driver_for(f"x{s.upper()}") for s in DRIVERS} == set(SUFFIX)
    with pytest.raises(ValueError, match="unknown output format '.csv'"):
        driver_for("x.csv")


def test_an_unwritable_path_is_one_line_naming_it(tmp_path, capsys):
    from pmcdt.cli import main

    stream = tmp_path / "m.pmcdt"
    stream.write_bytes(pmcdt.encode(MAPS["nested"]))
    bad = tmp_path / "no" / "such" / "dir" / "m.gpkg"
    assert main(["decode", str(stream), "-o", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and "GDAL cannot write it as GPKG" in err[0], err
