"""GeoParquet sources through pyarrow, read row group by row group.

GeoParquet (https://geoparquet.org) keeps its geometry column as WKB and
describes it in the file's ``geo`` metadata (primary column, encoding, CRS as
PROJJSON; no ``crs`` member means OGC:CRS84).  GDAL reads it only when built
with its Parquet driver, which the usual wheels are not, hence pyarrow.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import shapely

from .layer import Layer

#: The first bytes of every Parquet file.
MAGIC = b"PAR1"
#: Rows converted to shapely geometries at a time (bounds the WKB held at once).
BATCH_ROWS = 65536


def is_parquet(path: Path) -> bool:
    """Whether the file starts with the Parquet magic bytes."""
    with open(path, "rb") as f:
        return f.read(4) == MAGIC


def _geo_metadata(path: Path, schema) -> dict:
    meta = schema.metadata or {}
    if b"geo" not in meta:
        raise ValueError(f"{path}: a Parquet file without GeoParquet 'geo' metadata"
                         " (no geometry column is declared)")
    try:
        geo = json.loads(meta[b"geo"])
        geo["columns"][geo["primary_column"]]
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: malformed GeoParquet 'geo' metadata ({e!r})") from None
    return geo


def _crs(path: Path, column: dict) -> str | None:
    from .gdal import crs_string

    if "crs" not in column:
        return "OGC:CRS84"
    if column["crs"] is None:
        return None
    import pyproj

    try:
        crs = pyproj.CRS.from_json_dict(column["crs"])
        return "OGC:CRS84" if crs == pyproj.CRS("OGC:CRS84") else crs_string(crs)
    except pyproj.exceptions.CRSError as e:
        raise ValueError(f"{path}: GeoParquet CRS cannot be read ({e})") from None


def read_parquet(path: Path, layer: str | None = None, row_group: int | None = None) -> Layer:
    """Read the primary geometry column and every other column of a GeoParquet file (or of
    one of its row groups: the batches of `pmcdt.tiles`).

    Raises
    ------
    ValueError
        If the file is not GeoParquet, its geometry encoding is not WKB, its
        CRS cannot be read, a geometry is not valid WKB (naming the row), or
        a layer other than the file's one is asked for.
    """
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(path)
    except Exception as e:  # pyarrow raises ArrowInvalid, OSError, ...
        raise ValueError(f"{path}: cannot be read as Parquet ({e})") from None
    geo = _geo_metadata(path, pf.schema_arrow)
    gcol = geo["primary_column"]
    col = geo["columns"][gcol]
    if layer is not None and layer != path.stem:
        raise ValueError(f"{path} has no layer {layer!r} (GeoParquet has one: {path.stem!r})")
    encoding = str(col.get("encoding", "WKB"))
    if encoding.upper() != "WKB":
        raise ValueError(f"{path}: GeoParquet geometry encoding {encoding!r} is not supported;"
                         " write the file with WKB geometries (the default of GDAL and geopandas)")
    names = [n for n in pf.schema_arrow.names if n != gcol]
    geoms, parts = [], {n: [] for n in names}
    row = 0
    groups = None if row_group is None else [row_group]
    for batch in pf.iter_batches(batch_size=BATCH_ROWS, row_groups=groups):
        wkb = batch.column(gcol).to_numpy(zero_copy_only=False)
        try:
            geoms.append(shapely.from_wkb(wkb))
        except shapely.errors.GEOSException:
            bad = next(i for i, w in enumerate(wkb) if w is not None and
                       shapely.from_wkb(w, on_invalid="ignore") is None)
            raise ValueError(f"{path}: row {row + bad} of column {gcol!r} is not valid WKB"
                             ) from None
        for n in names:
            parts[n].append(batch.column(n).to_numpy(zero_copy_only=False))
        row += batch.num_rows
    geometries = np.empty(row, dtype=object)
    geometries[:] = list(np.concatenate(geoms)) if geoms else []
    columns = {n: np.concatenate(v) if v else np.empty(0, dtype=object)
               for n, v in parts.items()}
    return Layer(geometries=geometries, columns=columns, crs=_crs(path, col), source=str(path),
                 layer=path.stem)
