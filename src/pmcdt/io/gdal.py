"""GDAL sources (GeoPackage, Shapefile, GeoJSON, FlatGeobuf, ...) through pyogrio."""

from __future__ import annotations

import re
import sys
import threading
import types
from pathlib import Path

import numpy as np
import shapely

from .layer import Layer, data_bounds


def crs_string(crs) -> str | None:
    """``"EPSG:<code>"`` when pyproj identifies an EPSG code, else WKT, else None.

    Examples
    --------
    >>> crs_string("EPSG:4326")
    'EPSG:4326'
    >>> crs_string(None) is None
    True
    """
    if crs is None or crs == "":
        return None
    if isinstance(crs, str) and _EPSG.fullmatch(crs):
        return crs.upper()  # what GDAL reports for a CRS it identifies: no pyproj needed
    import pyproj

    c = pyproj.CRS.from_user_input(crs)
    epsg = c.to_epsg()
    return f"EPSG:{epsg}" if epsg is not None else c.to_wkt()


_EPSG = re.compile(r"(?i)EPSG:[1-9][0-9]*")
#: What ``pyogrio._compat`` imports only to learn whether it is installed and its version
#: (pandas and geopandas alone cost 0.5 s and 100 MB): stand-ins answer while pyogrio loads.
_PROBED = ("pandas", "geopandas", "pyproj", "pyarrow")


def _stand_in(name: str) -> types.ModuleType | None:
    """A module with only the installed distribution's ``__version__``, or None (absent)."""
    from importlib import metadata

    try:
        version = metadata.version(name)
    except metadata.PackageNotFoundError:
        return None
    mod = types.ModuleType(name)
    mod.__version__ = version
    return mod


def import_pyogrio() -> types.ModuleType:
    """``pyogrio`` (with ``pyogrio.raw`` and ``pyogrio.errors``) without importing pandas,
    geopandas, pyproj or pyarrow.

    pyogrio's ``_compat`` imports them only to record whether they are installed and their
    versions; while it loads, stand-ins that carry the installed versions take their place in
    ``sys.modules`` (None, an import error, for one not installed), so its flags are the ones a
    plain import gives; the real modules load, as usual, when something imports them.  Only
    in a process of one thread (no other thread may meet a stand-in): else a plain import.
    """
    if "pyogrio" in sys.modules or threading.active_count() > 1:
        # (with other threads, one of them could import a stand-in: a plain import then)
        import pyogrio
        import pyogrio.errors  # noqa: F401
        import pyogrio.raw  # noqa: F401

        return pyogrio
    placed = {m: _stand_in(m) for m in _PROBED if m not in sys.modules}
    sys.modules.update(placed)
    try:
        import pyogrio
        import pyogrio.errors  # noqa: F401
        import pyogrio.raw  # noqa: F401
    finally:
        for m, mod in placed.items():
            if sys.modules.get(m) is mod:
                del sys.modules[m]
    return pyogrio


def _lonlat_plausible(geoms: np.ndarray) -> bool:
    b = data_bounds(geoms)
    if b is None:
        return True
    xmin, ymin, xmax, ymax = b
    return -360.0 <= xmin and xmax <= 360.0 and -90.0 <= ymin and ymax <= 90.0


def read_gdal(path: Path, layer: str | None = None, skip: int = 0,
              count: int | None = None) -> Layer:
    """Read one vector layer through pyogrio (rows ``skip`` to ``skip + count``: all by default).

    Raises
    ------
    ValueError
        If the file cannot be opened, the layer does not exist (the message
        lists the layers), or the file has several layers and none was chosen.
    """
    pyogrio = import_pyogrio()
    from pyogrio.errors import DataLayerError, DataSourceError

    try:
        layers = pyogrio.list_layers(path)
    except DataSourceError as e:
        raise ValueError(f"{path}: cannot be read as a vector dataset ({e})") from None
    names = [str(n) for n in layers[:, 0]]
    if layer is None and len(names) > 1:
        raise ValueError(f"{path} has {len(names)} layers {names}: choose one with layer=...")
    if layer is not None and layer not in names:
        raise ValueError(f"{path} has no layer {layer!r} (layers: {names})")
    try:
        meta, fids, wkb, field_data = pyogrio.raw.read(path, layer=layer, return_fids=True,
                                                       skip_features=skip, max_features=count)
        info = pyogrio.read_info(path, layer=layer)
    except (DataLayerError, DataSourceError) as e:
        raise ValueError(f"{path}: {e}") from None
    if wkb is None:
        raise ValueError(f"{path}: layer {meta.get('layer_name') or layer or names[0]!r} has no "
                         "geometry (a CSV needs a WKT column or X/Y columns GDAL recognises)")
    geoms = np.empty(len(wkb), dtype=object)
    geoms[:] = list(_from_wkb(wkb, fids, path)) if len(wkb) else []
    columns: dict[str, np.ndarray] = {}
    fid_column = info.get("fid_column") or ""
    if fid_column and fid_column not in meta["fields"]:
        # GeoPackage and similar keep their primary key outside the fields.
        columns[fid_column] = np.asarray(fids, dtype=np.int64)
    for name, values in zip(meta["fields"], field_data, strict=False):
        columns[str(name)] = np.asarray(values)
    crs = crs_string(meta.get("crs"))
    notes = []
    if crs == "EPSG:4326" and path.suffix.lower() in (".geojson", ".json") \
            and not _lonlat_plausible(geoms):
        # GDAL reports every GeoJSON as WGS 84 (RFC 7946); coordinates beyond
        # lon/lat range show that this file is on some other, unnamed plane.
        notes.append("GeoJSON coordinates are outside lon/lat range: CRS EPSG:4326 dropped")
        crs = None
    return Layer(geometries=geoms, columns=columns, crs=crs, source=str(path),
                 layer=layer if layer is not None else (names[0] if names else None),
                 notes=notes)


def _from_wkb(wkb: np.ndarray, fids: np.ndarray, path: Path) -> np.ndarray:
    """Shapely geometries; ValueError naming the features GEOS cannot read (a ring of two
    points, say)."""
    try:
        return shapely.from_wkb(wkb)
    except shapely.errors.GEOSException:
        geoms = shapely.from_wkb(wkb, on_invalid="ignore")
        bad = [k for k, (g, b) in enumerate(zip(geoms, wkb)) if g is None and b is not None]
        if not bad:
            raise
        try:
            shapely.from_wkb(wkb[bad[0]])
        except shapely.errors.GEOSException as e:
            why = str(e)
        raise ValueError(f"{path}: {len(bad)} feature(s) have geometries GEOS cannot read, "
                         f"first feature {bad[0]} (fid {fids[bad[0]]}): {why}; fix or remove "
                         "them in the source") from None


def from_geodataframe(frame) -> Layer:
    """A layer from a GeoDataFrame (its active geometry column, every other column)."""
    gcol = frame.geometry.name
    geoms = np.empty(len(frame), dtype=object)
    geoms[:] = list(np.asarray(frame.geometry.array, dtype=object))
    columns = {str(c): frame[c].to_numpy() for c in frame.columns if c != gcol}
    return Layer(geometries=geoms, columns=columns, crs=crs_string(frame.crs),
                 source="GeoDataFrame", layer=None)
