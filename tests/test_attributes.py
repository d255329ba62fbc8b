"""Attribute columns through the stream: every value back as it was, in every client.

JSON has no NaN, no infinity, no dates, no bytes, and a JavaScript client reads numbers as
doubles; the ATTR table writes such values as JSON text and names the column's type
(docs/format.md section 7).  Found by feeding a column with an infinity: the Python encoder
wrote ``Infinity``, which is not JSON, and the browser decoder rejected the whole stream.
"""

from __future__ import annotations

import datetime as dt
import json
import zlib

import numpy as np
import pandas as pd
import pytest
import shapely

import pmcdt
from pmcdt.codec import StreamError, container
from pmcdt.codec.stream import _varint, attribute_text
from pmcdt.verify import verify

gpd = pytest.importorskip("geopandas")

BIG = 2**53 + 1  # the first integer a double cannot hold


def awkward_frame() -> gpd.GeoDataFrame:
    """Four boxes with every kind of column JSON cannot hold as it is."""
    n = 4
    boxes = [shapely.box(i, 0, i + 1, 1) for i in range(n)]
    return gpd.GeoDataFrame({
        "f": [1.5, np.nan, np.inf, -np.inf],
        "big": np.array([BIG, -BIG, 3, 2**62], dtype=np.int64),
        "ubig": np.array([2**64 - 1, 0, 1, 2], dtype=np.uint64),
        "small": [1, 2, 3, 4],
        "flag": [True, False, True, False],
        "s": ["a", None, "ü", ""],
        "when": pd.to_datetime(["2020-01-02", None, "1999-12-31 23:59:59", "2024-02-29"],
                               format="ISO8601"),
        "tz": pd.to_datetime(["2020-01-02T03:04:05+02:00"] * n),
        "day": [dt.date(2020, 1, 2), None, dt.date(1900, 1, 1), dt.date(2024, 2, 29)],
        "raw": [b"\x00\xff", b"", None, b"ab"],
    }, geometry=boxes)


@pytest.fixture(scope="module")
def awkward() -> gpd.GeoDataFrame:
    return awkward_frame()


@pytest.fixture(scope="module")
def stream(awkward) -> bytes:
    return pmcdt.encode(awkward, precision=0.5)


def test_attribute_json_is_strict_json(stream):
    raw = attribute_text(container.unpack(stream)["ATTR"]).decode("utf-8")
    table = json.loads(raw, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert table["types"] == {"f": "float", "big": "int", "ubig": "int", "when": "datetime",
                              "tz": "datetime", "day": "date", "raw": "bytes"}
    assert all(abs(v) <= 2**53 for c in table["columns"].values() for v in c
               if isinstance(v, (int, float)) and not isinstance(v, bool))


def test_every_value_comes_back_in_the_geodataframe(awkward, stream):
    got = pmcdt.decode(stream).to_geodataframe()
    for name in awkward.columns.drop("geometry"):
        want, have = awkward[name].tolist(), got[name].tolist()
        for w, h in zip(want, have):
            if w is None or (isinstance(w, float) and np.isnan(w)) or w is pd.NaT:
                assert h is None or h is pd.NaT or (isinstance(h, float) and np.isnan(h)), name
            else:
                assert h == w and type(h) is type(w) or pd.Timestamp(h) == pd.Timestamp(w), \
                    (name, w, h)
    assert got["f"].dtype == np.float64 and got["big"].dtype == np.int64
    assert got["ubig"].dtype == np.uint64
    assert str(got["when"].dtype).startswith("datetime64")
    assert got["tz"].iloc[0] == pd.Timestamp("2020-01-02T01:04:05Z")


def test_verify_accepts_the_awkward_columns(awkward, stream):
    result = verify(awkward, stream, precision=0.5)
    assert result["ok"], result["problems"]


def _payload(table) -> bytes:
    raw = json.dumps(table).encode()
    return _varint(len(raw)) + zlib.compress(raw)


def test_unknown_column_types_are_kept_as_json_and_bad_ones_rejected(stream):
    sections = container.unpack(stream)
    table = json.loads(attribute_text(sections["ATTR"]))
    table["types"]["small"] = "quaternion"  # a type from a newer encoder: keep the JSON
    sections["ATTR"] = _payload(table)
    d = pmcdt.decode(container.pack({k: v for k, v in sections.items() if k != "END "}))
    assert "small" not in d.column_types
    assert [f["properties"]["small"] for f in d.features] == [1, 2, 3, 4]
    table["types"] = {"no such column": "float"}
    sections["ATTR"] = _payload(table)
    with pytest.raises(StreamError, match="ATTR"):
        pmcdt.decode(container.pack({k: v for k, v in sections.items() if k != "END "}))


@pytest.mark.parametrize("unit", ["D", "s", "ms", "ns"])
def test_datetime64_columns_of_every_unit_are_written_as_iso_datetimes(unit):
    """A nanosecond datetime64's .item() is an int, a day one's a date: both must come out
    as ISO datetimes, which decoders check against the column's type."""
    import geopandas as gpd

    t = np.array(["2020-01-02T03:04:05", "NaT"], dtype="datetime64[s]").astype(f"M8[{unit}]")
    gdf = gpd.GeoDataFrame({"t": t}, geometry=[shapely.box(0, 0, 1, 1), shapely.box(1, 0, 2, 1)])
    d = pmcdt.decode(pmcdt.encode(gdf, precision=0.5))
    assert d.column_types["t"] == "datetime"
    got = d.to_geodataframe()["t"]
    assert got[0] == pd.Timestamp(t[0]) and pd.isna(got[1])


def _columns_of(frame) -> dict:
    """A frame's columns as `pmcdt.read` hands them over (numpy arrays, objects as read)."""
    return {c: frame[c].to_numpy() for c in frame.columns if c != "geometry"}


def test_columns_converted_per_column_equal_the_values_converted_one_by_one(awkward):
    """`json_column` (numpy per column) gives what `json_property` gives value by value, then
    through JSON: the ATTR text of the by-columns table is the same byte for byte."""
    from pmcdt.codec.attributes import (
        FeatureTable,
        attribute_table,
        column_types,
        encode_table,
        json_column,
        json_property,
    )

    cols = _columns_of(awkward)
    cols["when64"] = np.array(["2020-01-02T03:04", "NaT"] * 2, dtype="datetime64[m]")
    cols["ns"] = np.array(["2020-01-02T03:04:05.123456789", "NaT"] * 2, dtype="datetime64[ns]")
    cols["f32"] = np.array([0.1, np.nan, -np.inf, 3], dtype=np.float32)
    cols["u"] = np.array(["x", "ÿ", "", "a\"b"])
    cols["tup"] = np.array([(1, 2), None, (3,), ()] , dtype=object)
    cols["npint"] = np.array([np.int64(BIG), np.int32(1), None, 7], dtype=object)
    types = column_types(cols)
    assert types["ns"] == "datetime" and types["big"] == "int"
    for name, col in cols.items():
        one_by_one = json.loads(encode_table([json_property(v, types.get(name)) for v in col]))
        assert json_column(col, types.get(name)) == one_by_one, name
    ids = np.array(["a", "b", 3, 4], dtype=object)
    rows = [{"id": ids[k], "properties": {c: v[k] for c, v in cols.items()}}
            for k in range(len(ids))]
    by_rows = encode_table(attribute_table(rows, types))
    assert encode_table(FeatureTable(ids, cols).table(types)) == by_rows
    # The column equal to the ids (same values, same types) is stored once.
    table = FeatureTable(np.arange(4), {"k": np.arange(4), "j": np.arange(4.0)}).table()
    assert table["id_column"] == "k" and set(table["columns"]) == {"j"}


@pytest.mark.parametrize("text", [
    b'{"features":[{"id":9007199254740993}]}', b'{"features":[{"id":-9007199254740993}]}',
    b'{"features":[{"id":9007199254740992}]}', b'{"features":[{"id":1234567890123456}]}',
    b'{"features":[{"id":1e400}]}', b'{"features":[{"id":1E+0400}]}',
    b'{"features":[{"id":-1e-400}]}', b'{"features":[{"id":1' + b"0" * 320 + b'.5}]}',
    b'{"features":[{"id":0.12345678901234567890}]}', b'{"features":[{"id":NaN}]}',
    b'{"features":[{"id":"9007199254740993"}]}', b'{"features":[{"id":1}]} x',
    b'{"features":[{"id":12345678901234567e2}]}', b'[' * 70 + b']' * 70,
    b'{"features":[{"id":1,"properties":{"a":' + b'[' * 63 + b']' * 63 + b'}}]}',
])
def test_the_fast_table_parse_accepts_and_rejects_exactly_as_the_checked_one(text):
    """The plain C parse is used only where no number can break a rule; every other text is
    read again with a check per number: the same tables accepted, the same errors."""
    from pmcdt.codec import attributes as A

    def checked(raw):  # every number checked, as before the fast path
        try:
            t = json.loads(raw.decode(), parse_constant=A._no_constant, parse_int=A._safe_int,
                           parse_float=A._finite_float)
        except (ValueError, RecursionError) as e:
            return type(e).__name__
        return "deep" if A._depth(A._STRING.sub(b'""', raw)) > A.MAX_DEPTH else t

    def fast(raw):
        try:
            return A.load_table(raw)
        except ValueError as e:
            return "deep" if "nested" in str(e) else type(e).__name__

    want, got = checked(text), fast(text)
    assert (got == want) or (want == "JSONDecodeError" and got == "ValueError"), (want, got)


def test_decoded_features_by_columns_read_as_rows(stream, awkward):
    """A by-columns table decodes to `FeatureRows`: each feature made when asked for, equal to
    the rows it stands for, and the same GeoDataFrame as from those rows."""
    from pmcdt.codec.attributes import FeatureRows

    dm = pmcdt.decode(stream)
    assert isinstance(dm.features, FeatureRows)
    rows = list(dm.features)
    assert dm.features == rows and len(rows) == len(awkward)
    assert rows[1] == dm.features[1] and dm.features[1:3] == rows[1:3]
    a = dm.to_geodataframe()
    dm.features = rows
    b = dm.to_geodataframe()
    pd.testing.assert_frame_equal(pd.DataFrame(a.drop(columns="geometry")),
                                  pd.DataFrame(b.drop(columns="geometry")))
