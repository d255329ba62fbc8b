"""Reading GIS sources into polygon layers (:class:`~pmcdt.io.layer.Layer`).

Paths are read through GDAL (pyogrio) — GeoPackage, Shapefile, GeoJSON,
FlatGeobuf and whatever else GDAL opens — except TopoJSON, which is detected by
content and parsed here so that its integer grid is kept, and GeoParquet
(detected by content too), read through pyarrow.  A GeoDataFrame is
taken as it is.  Building the planar map from a layer is
:func:`pmcdt.planarmap.build`; :func:`pmcdt.read` does both.
"""

from __future__ import annotations

import os
from pathlib import Path

from .gdal import crs_string, from_geodataframe, read_gdal
from .layer import Layer, TopoGrid, data_bounds, select_ids
from .parquet import is_parquet, read_parquet
from .topojson import is_topojson, read_topojson

__all__ = ["LONLAT_CRS", "Layer", "TopoGrid", "crs_string", "read_layer", "select_ids"]

#: The CRS of a file that names none but lies within lon/lat range (`assume_lonlat`).
LONLAT_CRS = "OGC:CRS84"


def read_layer(source, layer: str | None = None) -> Layer:
    """Read one polygon layer from a path or a GeoDataFrame.

    Parameters
    ----------
    source : str, os.PathLike or GeoDataFrame
        The dataset.
    layer : str or None
        Layer (GDAL) or object (TopoJSON) name; needed when there are several.

    Returns
    -------
    Layer

    Raises
    ------
    ValueError
        On a missing file, an unreadable dataset, or an unknown layer.

    Examples
    --------
    >>> from pathlib import Path
    >>> read_layer(Path("no/such/file.gpkg"))
    Traceback (most recent call last):
    ...
    ValueError: no/such/file.gpkg: no such file
    """
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.exists():
            raise ValueError(f"{path}: no such file")
        if path.is_file() and is_topojson(path):
            return assume_lonlat(read_topojson(path, layer))
        if path.is_file() and is_parquet(path):
            return assume_lonlat(read_parquet(path, layer))
        return assume_lonlat(read_gdal(path, layer))
    if hasattr(source, "geometry") and hasattr(source, "columns"):
        if layer is not None:
            raise ValueError("layer= does not apply to a GeoDataFrame")
        return from_geodataframe(source)
    raise ValueError(f"cannot read {type(source).__name__}: expected a path or a GeoDataFrame")


def assume_lonlat(lay: Layer) -> Layer:
    """The one CRS rule for files, applied by encode, the server and so decode alike: a file
    that names no CRS and whose coordinates all lie within lon/lat range (x in [-180, 180],
    y in [-90, 90]) is read as `LONLAT_CRS` (longitude/latitude on WGS 84: the convention of
    TopoJSON and of RFC 7946 GeoJSON), with a note saying so.  Any other file without a CRS
    stays without one.  (A GeoDataFrame carries its own CRS, or deliberately none.)
    """
    if lay.crs is not None:
        return lay
    b = data_bounds(lay.geometries)
    if b is None:
        return lay
    x0, y0, x1, y1 = b
    if lay.topo_grid is not None:
        (tx, ty), (sx, sy) = lay.topo_grid.translate, lay.topo_grid.scale
        x0, x1 = sorted((tx + x0 * sx, tx + x1 * sx))
        y0, y1 = sorted((ty + y0 * sy, ty + y1 * sy))
    if -180.0 <= x0 and x1 <= 180.0 and -90.0 <= y0 and y1 <= 90.0:
        lay.crs = LONLAT_CRS
        lay.notes.append(f"the source names no CRS; its coordinates lie in lon/lat range, so "
                         f"it is read as {LONLAT_CRS}")
    return lay
