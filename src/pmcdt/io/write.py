"""Writing a decoded map to a GIS file (GeoPackage, GeoJSON, FlatGeobuf, Shapefile) through
pyogrio's raw writer: GDAL alone, no pandas or geopandas.

Each column gets the field type its values have, as `DecodedMap.to_geodataframe` would give
them: the stream's `column_types` first (float, datetime with its UTC offset, date, big int,
bytes), else what the JSON values are (integers, floats, booleans, text). Where that frame
could not be written as it is, this writes more: booleans with nulls as booleans (not
"True" text), dates as date fields, bytes as hex text (as the stream holds them, not
Python's ``b'...'``), integers beyond int64 as decimal text. Every feature keeps its row;
one left without area gets an empty geometry.
"""

from __future__ import annotations

import datetime as _dt
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from ..codec.decoded import DecodedMap
from .gdal import crs_string, import_pyogrio

#: Output drivers by file suffix.
DRIVERS = {".gpkg": "GPKG", ".geojson": "GeoJSON", ".json": "GeoJSON",
           ".shp": "ESRI Shapefile", ".fgb": "FlatGeobuf"}

#: A field: its values, and a null mask (None: no nulls beyond NaN / NaT), and per row the
#: GDAL time zone flag of a datetime field (100 + offset in 15 minutes; 0 unknown), or None.
Field = tuple[NDArray, NDArray[np.bool_] | None, NDArray[np.int64] | None]

_OFFSET = re.compile(r"(Z|[+-][0-9]{2}:[0-9]{2})$")


def driver_for(path: str | Path) -> str:
    """The GDAL driver that writes `path`, by its suffix; ValueError naming the known ones.

    Examples
    --------
    >>> driver_for("out.GPKG")
    'GPKG'
    >>> driver_for("out.txt")
    Traceback (most recent call last):
    ...
    ValueError: unknown output format '.txt'; use one of .gpkg, .geojson, .json, .shp, .fgb
    """
    suffix = Path(path).suffix.lower()
    try:
        return DRIVERS[suffix]
    except KeyError:
        raise ValueError(f"unknown output format {suffix!r}; use one of "
                         f"{', '.join(DRIVERS)}") from None


def write_map(dm: DecodedMap, path: str | Path, driver: str | None = None) -> int:
    """Write one row per feature of `dm`: its id (column named as `DecodedMap.columns`
    says), its properties typed as above, its polygons, the CRS when the stream names one.

    Parameters
    ----------
    dm : DecodedMap
    path : str or Path
        The file to write (replaced if it exists).
    driver : str or None
        GDAL driver; by default from the suffix (`driver_for`).

    Returns
    -------
    int
        The number of rows written.
    """
    _, columns = dm.columns()
    fields = {name: typed_field(values, dm.column_types.get(name))
              for name, values in columns.items()}
    geoms = dm.geometries()
    write_rows(path, geoms, fields, dm.grid.crs, driver)
    return len(geoms)


def write_triangles(dm: DecodedMap, path: str | Path, driver: str | None = None) -> int:
    """Write the triangulation of `dm`, one polygon per triangle with its ``face`` (the
    feature index, -1 outside every feature); returns the number of rows written."""
    xy = dm.grid.to_crs_coords(dm.points)
    tris = shapely.polygons(xy[dm.triangles]) if len(dm.triangles) else np.empty(0, object)
    write_rows(path, tris, {"face": (np.asarray(dm.triangle_face, np.int32), None, None)},
               dm.grid.crs, driver)
    return len(tris)


def write_rows(path: str | Path, geoms: NDArray[np.object_], fields: dict[str, Field],
               crs: str | None, driver: str | None = None) -> None:
    """Write shapely `geoms` with their `fields` through ``pyogrio.raw.write``."""
    pyogrio = import_pyogrio()
    driver = driver or driver_for(path)
    kinds = set(shapely.get_type_id(geoms).tolist())
    poly, multi = int(shapely.GeometryType.POLYGON), int(shapely.GeometryType.MULTIPOLYGON)
    if kinds == {poly}:
        gtype = "Polygon"
    elif kinds <= {poly, multi} and (kinds == {multi} or
                                     driver in pyogrio.raw.DRIVERS_NO_MIXED_SINGLE_MULTI):
        gtype = "MultiPolygon"  # promoted where the driver wants one type
    else:
        gtype = "Unknown"
    options = {}
    if driver == "FlatGeobuf" and shapely.is_empty(geoms).any():
        options["SPATIAL_INDEX"] = "NO"  # its index refuses an empty geometry: keep the row
    names = list(fields)
    tz = {n: f[2] for n, f in fields.items() if f[2] is not None}
    Path(path).unlink(missing_ok=True)
    errors = pyogrio.errors
    with warnings.catch_warnings():
        # pyogrio warns when there is no CRS; the caller says so once, in its own words.
        warnings.filterwarnings("ignore", message="'crs' was not provided")
        try:
            pyogrio.raw.write(str(path), shapely.to_wkb(geoms), [fields[n][0] for n in names],
                              names, field_mask=[fields[n][1] for n in names], driver=driver,
                              geometry_type=gtype, crs=crs_string(crs),
                              gdal_tz_offsets=tz or None, layer_options=options or None)
        except (errors.DataSourceError, errors.DataLayerError, errors.FieldError,
                errors.FeatureError, errors.GeometryError, errors.CRSError) as e:
            raise ValueError(f"{path}: GDAL cannot write it as {driver} ({e})") from None


def typed_field(values: list[Any], kind: str | None = None) -> Field:
    """A column of JSON values as a field of its type: the column type the stream names
    (`kind`), else the type its values share.

    Examples
    --------
    >>> typed_field([1.5, None, "Infinity"], "float")[0].tolist()
    [1.5, nan, inf]
    >>> typed_field([True, None])[0].tolist(), typed_field([True, None])[1].tolist()
    ([True, False], [False, True])
    """
    null = np.fromiter((v is None for v in values), dtype=bool, count=len(values))
    if kind == "float":
        return np.array([np.nan if v is None else float(v) for v in values], np.float64), None, None
    if kind == "datetime":
        return _datetimes(values, null)
    if kind == "date":
        return np.array([v or "NaT" for v in values], dtype="datetime64[D]"), None, None
    if kind == "bytes":
        return _text(values, null)  # hex, as the stream holds them
    if kind == "int":
        ints = [0 if v is None else int(v) for v in values]
        info = np.iinfo(np.int64)
        if all(info.min <= v <= info.max for v in ints):
            return np.array(ints, dtype=np.int64), (null if null.any() else None), None
        return _text([None if v is None else str(v) for v in values], null)
    return _plain(values, null)


def _plain(values: list[Any], null: NDArray[np.bool_]) -> Field:
    """An untyped column by what its values are, as a frame would infer it: integers (as
    floats when some are null), floats, booleans, else text (``str`` of each)."""
    types = set(map(type, values)) - {type(None)}
    if types == {bool}:
        return np.array([bool(v) for v in values]), (null if null.any() else None), None
    if types == {int} and not null.any():
        for dtype in (np.int64, np.uint64):
            info = np.iinfo(dtype)
            if info.min <= min(values) and max(values) <= info.max:
                return np.array(values, dtype=dtype), None, None
        return _text([str(v) for v in values], null)
    if types and types <= {int, float}:
        return np.array([np.nan if v is None else v for v in values], np.float64), None, None
    return _text([None if v is None else str(v) for v in values], null)


def _text(values: list[Any], null: NDArray[np.bool_]) -> Field:
    return np.array(values, dtype=object), null, None


def _datetimes(values: list[Any], null: NDArray[np.bool_]) -> Field:
    """ISO datetimes as naive datetime64 with each row's UTC offset as a GDAL flag."""
    local, flags, aware = [], np.zeros(len(values), np.int64), False
    for k, v in enumerate(values):
        if v is None:
            local.append("NaT")
            continue
        m = _OFFSET.search(v)
        local.append(v[:m.start()] if m else v)
        if m:
            aware = True
            off = _dt.datetime.fromisoformat("2000-01-01T00:00" + m.group(1)).utcoffset()
            flags[k] = 100 + int(off.total_seconds()) // 900
    return np.array(local, dtype="datetime64[us]"), None, (flags if aware else None)
