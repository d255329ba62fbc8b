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
from .layer import Layer, TopoGrid, select_ids
from .parquet import is_parquet, read_parquet
from .topojson import is_topojson, read_topojson

__all__ = ["Layer", "TopoGrid", "crs_string", "read_layer", "select_ids"]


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
            return read_topojson(path, layer)
        if path.is_file() and is_parquet(path):
            return read_parquet(path, layer)
        return read_gdal(path, layer)
    if hasattr(source, "geometry") and hasattr(source, "columns"):
        if layer is not None:
            raise ValueError("layer= does not apply to a GeoDataFrame")
        return from_geodataframe(source)
    raise ValueError(f"cannot read {type(source).__name__}: expected a path or a GeoDataFrame")
