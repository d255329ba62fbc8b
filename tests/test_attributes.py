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
