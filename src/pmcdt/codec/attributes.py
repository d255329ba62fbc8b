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
import re
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Column types a table may name (section 7).  A decoder keeps the JSON values of any other.
TYPES = ("float", "datetime", "date", "bytes", "int")

#: Integers a double holds exactly (JSON numbers in JavaScript).
SAFE_INT = 2**53

#: Arrays and objects nested deeper than this (the table itself counting) are rejected.
MAX_DEPTH = 64

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')
_DATE = re.compile(r"([0-9]{4})-([0-9]{2})-([0-9]{2})")
_DATETIME = re.compile(r"([0-9]{4})-([0-9]{2})-([0-9]{2})T([0-9]{2}):([0-9]{2}):([0-9]{2})"
                       r"(?:\.[0-9]{1,9})?(?:Z|[+-]([0-9]{2}):([0-9]{2}))?")
_HEX = re.compile(r"(?:[0-9a-f]{2})*")
_DECIMAL = re.compile(r"-?(?:0|[1-9][0-9]{0,19})")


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
    if isinstance(v, np.datetime64):  # .item() of a nanosecond one is an int
        if np.isnat(v):
            return None
        coarse = np.datetime_data(v.dtype)[0] in ("Y", "M", "W", "D", "h", "m")
        return np.datetime_as_string(v, unit="s" if coarse else None)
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
            kinds = set(map(type, values))  # every value is of one of these (per column)
            for t, cls in (("datetime", _dt.datetime), ("date", _dt.date), ("bytes", bytes),
                           ("float", float)):
                # datetime before date: a datetime is a date too.
                if values and all(issubclass(k, cls) for k in kinds):
                    out[name] = t
                    break
            else:
                if (values and all(issubclass(k, int) and not issubclass(k, bool)
                                   for k in kinds)
                        and (max(values) > SAFE_INT or min(values) < -SAFE_INT)):
                    out[name] = "int"
    return out


def json_property(v: Any, kind: str | None = None) -> Any:
    """A property value as the table holds it: `json_value`, and integers of an ``"int"``
    column (one with values beyond 2^53) as decimal text."""
    out = json_value(v)
    if kind == "int" and isinstance(out, int) and not isinstance(out, bool):
        return str(out)
    return out


_PLAIN = frozenset((int, str, bool, type(None)))


def json_column(values: Any, kind: str | None = None) -> list[Any]:
    """A whole column (or the ids) as `json_property` gives each value, built per column:
    numeric, string and datetime arrays are converted by numpy, object columns of plain
    ints and strings are taken as they are; only other values go one by one (and then
    through JSON, so that tuples become lists as a decoder reads them).

    Examples
    --------
    >>> json_column(np.array([1.5, np.nan, np.inf])), json_column(np.array([3, 4]), "int")
    ([1.5, None, 'Infinity'], ['3', '4'])
    >>> json_column(np.array(["2020-01-02", "NaT"], dtype="datetime64[D]"))
    ['2020-01-02T00:00:00', None]
    """
    col = values if isinstance(values, np.ndarray) else None
    kindc = col.dtype.kind if col is not None else "O"
    if kindc in "iub":
        out = col.tolist()
        return list(map(str, out)) if kind == "int" and kindc != "b" else out
    if kindc == "f":
        out = col.tolist()
        for k in np.flatnonzero(~np.isfinite(col)).tolist():
            v = out[k]
            out[k] = None if v != v else ("Infinity" if v > 0 else "-Infinity")
        return out
    if kindc == "U":
        return col.tolist()
    if kindc == "M":
        coarse = np.datetime_data(col.dtype)[0] in ("Y", "M", "W", "D", "h", "m")
        text = np.datetime_as_string(col, unit="s" if coarse else None).tolist()
        nat = np.flatnonzero(np.isnat(col)).tolist()
        for k in nat:
            text[k] = None
        return text
    out = values.tolist() if col is not None else list(values)
    if _PLAIN.issuperset(map(type, out)):
        return out if kind != "int" else [
            str(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in out]
    out = [json_property(v, kind) for v in out]
    if not _PLAIN.union((float,)).issuperset(map(type, out)):
        out = json.loads(encode_table(out))  # as a decoder reads them: tuples become lists
    return out


@dataclass
class FeatureTable:
    """Feature ids and attribute columns, one array (or list) per column: the encoder's
    features, converted to JSON per column (`json_column`), never per feature.

    Attributes
    ----------
    ids : ndarray or list
        One id per feature index.
    columns : dict of str to ndarray or list
        Every property, in order, each as long as `ids`.
    """

    ids: Any
    columns: dict[str, Any]

    def __len__(self) -> int:
        return len(self.ids)

    @classmethod
    def from_rows(cls, features: list[dict[str, Any]]) -> FeatureTable | None:
        """The table of ``{"id", "properties"}`` rows; None unless every row has the same
        property names in the same order (then only the by-rows form holds them)."""
        names = list(features[0].get("properties", {})) if features else []
        if any(list(f.get("properties", {})) != names for f in features):
            return None
        return cls([f["id"] for f in features],
                   {c: [f["properties"][c] for f in features] for c in names})

    def take(self, rows: NDArray[np.int64]) -> FeatureTable:
        """The features `rows`, in that order."""
        def pick(col):
            return col[rows] if isinstance(col, np.ndarray) else [col[k] for k in rows.tolist()]
        return FeatureTable(pick(self.ids), {c: pick(v) for c, v in self.columns.items()})

    def table(self, types: dict[str, str] | None = None) -> dict[str, Any]:
        """The by-columns ATTR table (section 7) of the features, typed by `types` (the
        same table `attribute_table` gives for the rows `json_features` makes of them)."""
        types = types or {}
        ids = json_column(self.ids)
        cols = {c: json_column(v, types.get(c)) for c, v in self.columns.items()}
        id_types = list(map(type, ids))
        id_column = next((c for c, v in cols.items()
                          if v == ids and list(map(type, v)) == id_types), None)
        table = {"names": list(cols), "id_column": id_column, "ids": ids,
                 "columns": {c: v for c, v in cols.items() if c != id_column}}
        typed = {c: t for c, t in types.items() if c in table["columns"] and t in TYPES}
        if typed:
            table["types"] = typed
        return table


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
    """The ATTR table of ``{"id", "properties"}`` rows: by columns when every feature has the
    same properties (`FeatureTable.table`: it compresses far better; the id column stored
    once, the column types named), else one object per feature (`json_features`)."""
    ft = FeatureTable.from_rows(features)
    return ft.table(types) if ft is not None else {"features": json_features(features, types)}


def encode_table(table: Any) -> bytes:
    """The table as compact UTF-8 JSON (strict: no NaN or infinity can slip through)."""
    try:
        return json.dumps(table, separators=(",", ":"), ensure_ascii=False, allow_nan=False,
                          default=_json_default).encode("utf-8")
    except ValueError as e:
        raise ValueError(f"attributes: {e}") from None


def parse_table(raw: bytes) -> tuple[list[dict[str, Any]], dict[str, str]]:
    """The features and column types of an ATTR table's JSON text, checked as section 7 of
    docs/format.md says every decoder must: strict UTF-8 JSON, no NaN or infinity, no number
    beyond a double's range, no integer literal beyond 2^53, no nesting deeper than
    `MAX_DEPTH`, and every value of a typed column of its type.

    Raises
    ------
    ValueError
        Naming what is wrong (and the column and row of a value).
    """
    return read_table(raw)[1:]


def read_table(raw: bytes, rows: bool = True
               ) -> tuple[Any, list[dict[str, Any]] | None, dict[str, str]]:
    """`parse_table`, with the JSON value of the whole text first (its ``tile`` member too);
    with ``rows=False`` the text is checked alike but no feature rows are made (None)."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"not UTF-8 ({e})") from None
    table = load_table(raw, text)
    features, types = read_attribute_table(table, rows)
    for name, kind in types.items():
        check_column(name, table["columns"][name], kind)
    return table, features, types


def load_table(raw: bytes, text: str | None = None) -> Any:
    """The JSON value of an ATTR text, checked as `parse_table` says (numbers, nesting).

    The plain C parser reads it first; only a text holding a number that might break a rule
    (an integer of 16 digits or more, an exponent of three digits or more, 200 digits in a
    row) or that does not parse is read again with a check on every number, which names the
    number at fault.
    """
    text = raw.decode("utf-8") if text is None else text
    try:
        table = json.loads(text, parse_constant=_no_constant)
    except (ValueError, RecursionError):
        table = None
    # Measured on valid JSON only: every string is then closed, and the scans linear.
    bare = None if table is None else _STRING.sub(b'""', raw)
    if bare is None or (_maybe_risky(bare) and _RISKY.search(bare)):
        try:
            table = json.loads(text, parse_constant=_no_constant, parse_int=_safe_int,
                               parse_float=_finite_float)
        except json.JSONDecodeError as e:
            raise ValueError(f"not strict JSON ({e})") from None
        except RecursionError:
            raise ValueError(f"JSON nested more than {MAX_DEPTH} deep") from None
        bare = _STRING.sub(b'""', raw)
    if _depth(bare) > MAX_DEPTH:
        raise ValueError(f"JSON nested more than {MAX_DEPTH} deep")
    return table


#: Numbers (strings blanked out) that a rule of section 7 might reject: integer literals of
#: 16 digits or more, exponents of three digits or more, long digit runs (a huge mantissa).
_RISKY = re.compile(rb"(?<![0-9.eE+\-])-?[0-9]{16,}(?![0-9.eE])|[eE][+\-]?[0-9]{3,}|[0-9]{200}")


def _maybe_risky(bare: bytes) -> bool:
    """Whether `_RISKY` can match at all: a run of 16 digits, or 3 after an exponent's e (a
    scan in numpy, 20x faster than the regex, which then runs only when this holds)."""
    a = np.frombuffer(bare, dtype=np.uint8)
    digit = np.r_[False, (a >= 48) & (a <= 57), False].view(np.int8)
    edges = np.flatnonzero(np.diff(digit))
    start, length = edges[::2], edges[1::2] - edges[::2]
    if length.max(initial=0) >= 16:
        return True
    s = start[length >= 3]
    before = np.where(s >= 1, a[np.maximum(s - 1, 0)], 0)
    signed = np.isin(before, (43, 45)) & (s >= 2)
    before = np.where(signed, a[np.maximum(s - 2, 0)], before)
    return bool(np.isin(before, (69, 101)).any())


def _depth(bare: bytes) -> int:
    """How deep arrays and objects nest in a JSON text whose strings are blanked out."""
    bare = np.frombuffer(bare, dtype=np.uint8)
    step = np.isin(bare, (91, 123)).astype(np.int32) - np.isin(bare, (93, 125))
    return int(np.cumsum(step).max(initial=0))


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _safe_int(text: str) -> int:
    digits = len(text.lstrip("-"))  # JSON has no leading zeros: 17 digits are beyond 2^53
    if digits > 16 or (digits == 16 and abs(int(text)) > SAFE_INT):
        raise ValueError(f"the integer {text[:30]}{'...' if len(text) > 30 else ''} is beyond "
                         "2^53 (a double does not hold it: write it as text, type int)")
    return int(text)


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(f"the number {text[:30]} is beyond a double's range")
    return v


def check_column(name: str, values: list[Any], kind: str) -> None:
    """Raise ValueError unless every value of a column is of its named type (section 7)."""
    allowed = _NUMBER_TYPES.get(kind)
    if allowed is not None and allowed.issuperset(map(type, values)):
        return
    for k, v in enumerate(values):
        if v is not None and not _of_type(v, kind):
            raise ValueError(f"column {name!r} of type {kind}: row {k} holds "
                             f"{json.dumps(v)[:60]}")


#: Per numeric type, the value types that are always of it (a column of only these passes).
_NUMBER_TYPES = {"float": frozenset((int, float, type(None))), "int": frozenset((int, type(None)))}


def _of_type(v: Any, kind: str) -> bool:
    if kind == "float":
        return (isinstance(v, (int, float)) and not isinstance(v, bool)) or v in (
            "Infinity", "-Infinity")
    if kind == "int":  # an integral number (JavaScript cannot tell 3 from 3.0) or text
        return (isinstance(v, int) and not isinstance(v, bool)) or (
            isinstance(v, float) and v.is_integer()) or (
            isinstance(v, str) and _DECIMAL.fullmatch(v) is not None)
    if not isinstance(v, str):
        return False
    if kind == "bytes":
        return _HEX.fullmatch(v) is not None
    m = (_DATE if kind == "date" else _DATETIME).fullmatch(v)
    if m is None:
        return False
    f = [int(x) for x in m.groups() if x is not None]
    try:
        _dt.date(*f[:3])
    except ValueError:
        return False
    return kind == "date" or (f[3] < 24 and f[4] < 60 and f[5] < 60
                              and (len(f) < 7 or (f[6] < 24 and f[7] < 60)))


def read_attribute_table(attrs: Any, rows: bool = True
                         ) -> tuple[list[dict[str, Any]] | None, dict[str, str]]:
    """The features of a parsed ATTR table (None unless `rows`: checked only), and its column
    types; ValueError if malformed."""
    if not isinstance(attrs, dict):
        raise ValueError("the table is not an object")
    if "features" in attrs:
        features = attrs["features"]
        ok = isinstance(features, list) and all(
            isinstance(f, dict) and "id" in f and isinstance(f.get("properties", {}), dict)
            for f in features)
        if not ok:
            raise ValueError("features must be a list of {id, properties} objects")
        return features, {}
    missing = [k for k in ("names", "id_column", "ids", "columns") if k not in attrs]
    if missing:
        raise ValueError(f"no member {missing[0]!r} (nor 'features')")
    names, id_column, ids, columns = (attrs["names"], attrs["id_column"], attrs["ids"],
                                      attrs["columns"])
    if not (isinstance(names, list) and all(isinstance(c, str) for c in names)
            and len(set(names)) == len(names)):
        raise ValueError("names must be a list of distinct strings")
    if not (id_column is None or (isinstance(id_column, str) and id_column in names)):
        raise ValueError("id_column must be null or one of names")
    if not (isinstance(ids, list) and isinstance(columns, dict)
            and set(columns) == set(names) - {id_column}):
        raise ValueError("columns must hold every name but id_column")
    for c, v in columns.items():
        if not (isinstance(v, list) and len(v) == len(ids)):
            raise ValueError(f"column {c!r} is not a list of {len(ids)} values")
    types = attrs.get("types", {})
    if not (isinstance(types, dict) and set(types) <= set(columns)
            and all(isinstance(t, str) for t in types.values())):
        raise ValueError("types must map column names to type names")
    features = (FeatureRows(ids, {c: ids if c == id_column else columns[c] for c in names})
                if rows else None)
    return features, {c: t for c, t in types.items() if t in TYPES}


class FeatureRows(list):
    """The features of a by-columns table: the list of ``{"id", "properties"}`` objects it
    stands for (section 7), made per column with ``zip`` (no value handled alone), which
    also keeps the columns as they are (`ids`, `columns`) for a frame made per column.

    Examples
    --------
    >>> rows = FeatureRows([7, 8], {"name": ["a", "b"], "pk": [7, 8]})
    >>> rows[1], len(rows), rows.columns["name"]
    ({'id': 8, 'properties': {'name': 'b', 'pk': 8}}, 2, ['a', 'b'])
    """

    def __init__(self, ids: list[Any], columns: dict[str, list[Any]]):
        names = list(columns)
        props = (map(dict, map(partial(zip, names), zip(*columns.values()))) if names
                 else ({} for _ in ids))
        super().__init__({"id": i, "properties": p} for i, p in zip(ids, props))
        self.ids = ids
        self.columns = columns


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
        if str not in set(map(type, values)):
            return np.array(values, dtype=np.float64)  # None becomes NaN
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
