"""The ATTR section: feature ids and attribute columns as JSON, and their types (docs/format.md
section 7).

JSON has no NaN, no infinity, no dates and no bytes, and a JavaScript client reads every
number as a double (integers beyond 2^53 would change).  Every value is written as JSON
(`json_value`: missing values as null, infinities as the strings ``"Infinity"`` and
``"-Infinity"``, dates as ISO 8601 text, bytes as hex; an integer column with values beyond
2^53 as decimal text), and the table names the type of each column whose values need one to
come back as they were (`column_types`), so that `DecodedMap.to_geodataframe` gives floats,
dates, bytes and big integers back, not their text, and every client reads the same values.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Column types a table may name (section 7).  A decoder keeps the JSON values of any other.
TYPES = ("float", "datetime", "date", "bytes", "int")

#: Integers a double holds exactly (JSON numbers in JavaScript).
SAFE_INT = 2**53


def json_value(v: Any) -> Any:
    """An attribute value as JSON: numpy scalars unwrapped, NaN as null, infinities as the
    strings "Infinity" / "-Infinity", dates as ISO text, bytes as hex.

    Examples
    --------
    >>> json_value(np.float64("nan")) is None, json_value(-np.inf), json_value(np.int32(7))
    (True, '-Infinity', 7)
    >>> json_value(_dt.date(2024, 2, 29)), json_value(b"\\x01\\xff")
    ('2024-02-29', '01ff')
    """
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None if v != v else ("Infinity" if v > 0 else "-Infinity")
    if hasattr(v, "isoformat"):
        return v.isoformat()
    if isinstance(v, bytes):
        return v.hex()
    return v


def column_types(columns: dict[str, NDArray]) -> dict[str, str]:
    """The type (one of `TYPES`) of each column whose JSON values need one to read back.

    Examples
    --------
    >>> column_types({"a": np.array([1.5, np.nan]), "n": np.array([1, 2]),
    ...               "d": np.array(["2020-01-02"], dtype="datetime64[s]"),
    ...               "o": np.array([_dt.date(2020, 1, 2), None], dtype=object)})
    {'a': 'float', 'd': 'datetime', 'o': 'date'}
    """
    out = {}
    for name, col in columns.items():
        col = np.asarray(col)
        if col.dtype.kind == "f":
            out[name] = "float"
        elif col.dtype.kind in "iu" and len(col) and (
                int(col.max()) > SAFE_INT or int(col.min()) < -SAFE_INT):
            out[name] = "int"
        elif col.dtype.kind == "M":
            out[name] = "datetime"
        elif col.dtype.kind == "O":
            values = [v for v in col.tolist() if v is not None and v == v]
            for t, cls in (("datetime", _dt.datetime), ("date", _dt.date), ("bytes", bytes),
                           ("float", float)):
                # datetime before date: a datetime is a date too.
                if values and all(isinstance(v, cls) for v in values):
                    out[name] = t
                    break
            else:
                if (values and all(isinstance(v, int) and not isinstance(v, bool)
                                   for v in values)
                        and any(abs(v) > SAFE_INT for v in values)):
                    out[name] = "int"
    return out


def json_property(v: Any, kind: str | None = None) -> Any:
    """A property value as the table holds it: `json_value`, and integers of an ``"int"``
    column (one with values beyond 2^53) as decimal text."""
    out = json_value(v)
    if kind == "int" and isinstance(out, int) and not isinstance(out, bool):
        return str(out)
    return out


def json_features(features: list[dict[str, Any]], types: dict[str, str] | None = None
                  ) -> list[dict[str, Any]]:
    """Features as a decoder reads them back: every id and property value through
    `json_property` (with the column's type), then through JSON (tuples become lists)."""
    types = types or {}
    out = [{"id": json_value(f["id"]),
            "properties": {k: json_property(v, types.get(k))
                           for k, v in f.get("properties", {}).items()}}
           for f in features]
    return json.loads(encode_table(out))


def attribute_table(features: list[dict[str, Any]], types: dict[str, str] | None = None
                    ) -> dict[str, Any]:
    """The ATTR table of features as `json_features` gives them (with the same `types`): by
    columns when every feature has the same properties (it compresses far better; the id
    column stored once, the column types named), else one object per feature."""
    names = list(features[0]["properties"]) if features else []
    if any(list(f["properties"]) != names for f in features):
        return {"features": features}
    ids = [f["id"] for f in features]
    id_column = next((c for c in names if all(f["properties"][c] == f["id"] and
                                              type(f["properties"][c]) is type(f["id"])
                                              for f in features)), None)
    table = {"names": names, "id_column": id_column, "ids": ids,
             "columns": {c: [f["properties"][c] for f in features]
                         for c in names if c != id_column}}
    typed = {c: t for c, t in (types or {}).items() if c in table["columns"] and t in TYPES}
    if typed:
        table["types"] = typed
    return table


def encode_table(table: Any) -> bytes:
    """The table as compact UTF-8 JSON (strict: no NaN or infinity can slip through)."""
    try:
        return json.dumps(table, separators=(",", ":"), ensure_ascii=False, allow_nan=False,
                          default=_json_default).encode("utf-8")
    except ValueError as e:
        raise ValueError(f"attributes: {e}") from None


def read_attribute_table(attrs: Any) -> tuple[list[dict[str, Any]], dict[str, str]]:
    """The features of a parsed ATTR table, and its column types; TypeError if malformed."""
    if not isinstance(attrs, dict):
        raise TypeError("the table is not an object")
    if "features" in attrs:
        features = attrs["features"]
        ok = isinstance(features, list) and all(
            isinstance(f, dict) and "id" in f and isinstance(f.get("properties", {}), dict)
            for f in features)
        if not ok:
            raise TypeError("features must be a list of {id, properties} objects")
        return features, {}
    names, id_column, ids, columns = (attrs["names"], attrs["id_column"], attrs["ids"],
                                      attrs["columns"])
    types = attrs.get("types", {})
    if not (isinstance(names, list) and isinstance(ids, list) and isinstance(columns, dict)
            and set(columns) | ({id_column} - {None}) == set(names)
            and (id_column is None or id_column not in columns)
            and all(isinstance(v, list) and len(v) == len(ids) for v in columns.values())):
        raise TypeError("inconsistent columns")
    if not (isinstance(types, dict) and set(types) <= set(columns)
            and all(isinstance(t, str) for t in types.values())):
        raise TypeError("types must map column names to type names")
    features = [{"id": fid, "properties": {c: fid if c == id_column else columns[c][k]
                                           for c in names}}
                for k, fid in enumerate(ids)]
    return features, {c: t for c, t in types.items() if t in TYPES}


def typed_column(values: list[Any], kind: str) -> Any:
    """A column's JSON values as the type the table names (for a GeoDataFrame).

    Examples
    --------
    >>> typed_column([1.5, None, "Infinity"], "float").tolist()
    [1.5, nan, inf]
    >>> typed_column(["2020-01-02", None], "date")
    [datetime.date(2020, 1, 2), None]
    >>> typed_column(["9007199254740993", "-1"], "int").tolist()
    [9007199254740993, -1]
    """
    if kind == "float":
        return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)
    if kind == "datetime":
        import pandas as pd

        return pd.to_datetime(pd.Series(values, dtype=object), format="ISO8601")
    if kind == "date":
        return [None if v is None else _dt.date.fromisoformat(v) for v in values]
    if kind == "bytes":
        return [None if v is None else bytes.fromhex(v) for v in values]
    if kind == "int":
        ints = [None if v is None else int(v) for v in values]
        if any(v is None for v in ints):
            import pandas as pd

            return pd.array(ints, dtype="Int64" if _fits(ints, np.int64) else object)
        for dtype in (np.int64, np.uint64):
            if _fits(ints, dtype):
                return np.array(ints, dtype=dtype)
        return ints
    return values


def _fits(ints: list, dtype) -> bool:
    info = np.iinfo(dtype)
    return all(v is None or info.min <= v <= info.max for v in ints)


def _json_default(v: Any) -> Any:
    out = json_value(v)
    if out is v:
        raise TypeError(f"attribute value {v!r} of type {type(v).__name__} is not "
                        f"JSON-serializable")
    return out
