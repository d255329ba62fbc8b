"""Sources -> collections: what the server serves, prepared once at startup.

A path becomes one collection per polygon layer: every object of a TopoJSON
topology, every polygon layer of a GDAL dataset (GeoPackage, Shapefile,
GeoJSON, FlatGeobuf, ...).  Each collection keeps

- the features' geometries in CRS84 (reprojected with pyproj when the source
  CRS differs), an STRtree over them for bbox queries, and every feature
  already serialized as GeoJSON, so that an ``/items`` answer is a join of
  byte strings and costs no geometry work;
- the same geometries in the units of the map's integer grid (docs/design.md,
  chosen exactly as :func:`pmcdt.read` would for the whole
  source), so that a clipped map is built on the same grid as the whole map.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from ..codec.attributes import json_value
from ..io import Layer, read_layer, select_ids
from ..io.topojson import is_topojson

log = logging.getLogger("pmcdt.server")

#: The CRS of every item the server returns (OGC API Features Part 1).
CRS84 = "http://www.opengis.net/def/crs/OGC/1.3/CRS84"
_POLYGONAL = ("Polygon", "MultiPolygon", "GeometryCollection")


@dataclass
class Collection:
    """One served layer.

    Attributes
    ----------
    id : str
        The collection id in URLs.
    title : str
    source : str
        Path of the file (and layer) it was read from.
    ids : ndarray of object
        The feature ids (unique), as :func:`pmcdt.read` chooses them.
    columns : dict of str to ndarray
        Attribute columns, one value per feature.
    geoms84 : ndarray of shapely geometries
        Feature geometries in CRS84 (or as stored, if ``crs84`` is False).
    crs84 : bool
        Whether ``geoms84`` really are CRS84 (False for a source whose CRS is
        unknown and whose coordinates are not lon/lat).
    crs : str or None
        The source CRS (``"EPSG:<code>"``, WKT, or None).
    grid_origin, grid_scale : tuple of float
        The integer grid of the map, in source CRS units.
    geoms_grid : ndarray of shapely geometries
        The geometries in grid units (floats; integers for TopoJSON).
    extent_grid : tuple of float
        Bounds of ``geoms_grid``.
    fingerprint : str
        Changes when the source file changes; part of every ETag.
    """

    id: str
    title: str
    source: str
    ids: NDArray[np.object_]
    columns: dict[str, NDArray]
    geoms84: NDArray[np.object_]
    crs84: bool
    crs: str | None
    grid_origin: tuple[float, float]
    grid_scale: tuple[float, float]
    geoms_grid: NDArray[np.object_]
    fingerprint: str
    notes: list[str] = field(default_factory=list)
    #: Whether the source CRS is lon/lat WGS 84 (a bbox is a box in it).
    lonlat: bool = False
    #: Lazily filled by pmcdt.server.maps: repaired grid geometries, CRS84 -> source transformer.
    valid_grid: NDArray[np.object_] | None = field(default=None, repr=False)
    from84: Any = field(default=None, repr=False)
    tree84: shapely.STRtree = field(init=False, repr=False)
    tree_grid: shapely.STRtree = field(init=False, repr=False)
    feature_json: list[bytes] = field(init=False, repr=False)
    index_of: dict[str, int] = field(init=False, repr=False)
    extent84: tuple[float, float, float, float] = field(init=False)
    extent_grid: tuple[float, float, float, float] = field(init=False)

    def __post_init__(self) -> None:
        self.tree84 = shapely.STRtree(self.geoms84)
        self.tree_grid = shapely.STRtree(self.geoms_grid)
        self.index_of = {str(v): k for k, v in enumerate(self.ids)}
        self.extent84 = _bounds(self.geoms84)
        self.extent_grid = _bounds(self.geoms_grid)
        self.feature_json = _serialize(self.ids, self.columns, self.geoms84)

    def __len__(self) -> int:
        return len(self.ids)

    def feature(self, k: int) -> bytes:
        """Feature ``k`` as a GeoJSON Feature (UTF-8 bytes)."""
        return self.feature_json[k]


def _bounds(geoms: NDArray[np.object_]) -> tuple[float, float, float, float]:
    present = geoms[~shapely.is_missing(geoms)] if len(geoms) else geoms
    if not len(present):
        return (0.0, 0.0, 0.0, 0.0)
    b = shapely.total_bounds(present)
    return tuple(float(v) for v in b)  # type: ignore[return-value]


def _serialize(ids, columns: dict[str, NDArray], geoms) -> list[bytes]:
    """Every feature as a GeoJSON Feature, once (the items answers only join them)."""
    names = list(columns)
    geo = shapely.to_geojson(geoms)  # None for missing geometries
    out = []
    for k in range(len(ids)):
        props = {c: json_value(columns[c][k]) for c in names}
        g = geo[k] if geo[k] is not None else "null"
        fid = json.dumps(json_value(ids[k]))
        pj = json.dumps(props, separators=(",", ":"), default=str)
        out.append(f'{{"type":"Feature","id":{fid},"geometry":{g},"properties":{pj}}}'.encode())
    return out


def _fingerprint(path: Path, layer: str | None) -> str:
    st = path.stat()
    h = hashlib.sha1(f"{path.resolve()}|{layer}|{st.st_size}|{st.st_mtime_ns}".encode())
    return h.hexdigest()[:16]


def _is_lonlat_crs(crs: str) -> bool:
    """Whether a CRS is WGS 84 longitude/latitude (EPSG:4326 or CRS84): no reprojection."""
    import pyproj

    c = pyproj.CRS.from_user_input(crs)
    return c.is_geographic and c.equals(pyproj.CRS.from_user_input("OGC:CRS84"),
                                        ignore_axis_order=True)


def collection_from_layer(cid: str, lay: Layer, fingerprint: str,
                          id_field: str | None = None, title: str | None = None) -> Collection:
    """Prepare a collection from a layer read by :func:`pmcdt.io.read_layer`.

    Parameters
    ----------
    cid : str
        Collection id.
    lay : Layer
    fingerprint : str
        Goes into the ETags of the collection's maps.
    id_field : str, optional
        As :func:`pmcdt.read`.

    Raises
    ------
    ValueError
        If the layer has no polygon feature or its ids are not unique.
    """
    from ..planarmap.quantize import choose_grid

    ids, _how = select_ids(lay, id_field)
    geoms = lay.geometries
    notes = list(lay.notes)
    kinds = {g.geom_type for g in geoms if g is not None and not g.is_empty}
    if not kinds or not kinds <= set(_POLYGONAL):
        raise ValueError(f"{lay.source}: layer {lay.layer!r} is not a polygon layer "
                         f"(geometry types {sorted(kinds)})")

    # CRS coordinates of the source.
    topo = lay.topo_grid
    if topo is not None:
        t, s = np.asarray(topo.translate), np.asarray(topo.scale)
        geoms_crs = shapely.transform(geoms, lambda c: c * s + t)
    else:
        geoms_crs = geoms
    crs = lay.crs
    crs84 = True
    if crs is None:
        # pmcdt.io.assume_lonlat has read a file in lon/lat range as CRS84 already.
        notes.append("source names no CRS and is not lon/lat: items are served in the "
                     "source's own coordinates, not CRS84")
        crs84 = False
        geoms84 = geoms_crs
    elif _is_lonlat_crs(crs):
        geoms84 = geoms_crs
    else:
        import pyproj

        tr = pyproj.Transformer.from_crs(crs, "OGC:CRS84", always_xy=True)

        def reproject(c: NDArray) -> NDArray:
            x, y = tr.transform(c[:, 0], c[:, 1])
            return np.column_stack([x, y])

        geoms84 = shapely.transform(geoms_crs, reproject)

    # The map's grid, as pmcdt.read chooses it for the whole source.
    xy = shapely.get_coordinates(geoms)
    grid = choose_grid(xy, topo)
    if topo is not None:
        shift = np.rint((np.asarray(grid.origin) - np.asarray(topo.translate))
                        / np.asarray(topo.scale))
        geoms_grid = shapely.transform(geoms, lambda c: c - shift) if shift.any() else geoms
    else:
        o, s = np.asarray(grid.origin), np.asarray(grid.scale)
        geoms_grid = shapely.transform(geoms, lambda c: (c - o) / s)

    for n in notes:
        log.info("%s: %s", cid, n)
    return Collection(id=cid, title=title or cid, source=lay.source + (
        f" (layer {lay.layer})" if lay.layer else ""), ids=ids, columns=dict(lay.columns),
        geoms84=geoms84, crs84=crs84, crs=crs, grid_origin=tuple(grid.origin),
        grid_scale=tuple(grid.scale), geoms_grid=geoms_grid, fingerprint=fingerprint,
        notes=notes, lonlat=crs84 and crs is not None and _is_lonlat_crs(crs))


def source_layers(path: Path) -> list[str | None]:
    """The polygon layers of a path: TopoJSON objects or GDAL layers (None: the only one)."""
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    if path.is_file() and is_topojson(path):
        with open(path, encoding="utf-8") as f:
            topo = json.load(f)
        return list(topo.get("objects") or {})
    from ..io.gdal import import_pyogrio

    try:
        layers = import_pyogrio().list_layers(path)
    except Exception as e:  # pyogrio raises its own DataSourceError
        raise ValueError(f"{path}: cannot be read as a vector dataset ({e})") from None
    names = []
    for name, gtype in layers:
        if gtype is None or any(k in str(gtype) for k in ("Polygon", "Unknown", "Geometry")):
            names.append(str(name))
    return names


_ID_RE = re.compile(r"[^A-Za-z0-9_.-]+")


def _slug(text: str) -> str:
    return _ID_RE.sub("-", text).strip("-") or "map"


def load_collections(paths: Iterable[str | os.PathLike], id_field: str | None = None
                     ) -> dict[str, Collection]:
    """Read every polygon layer of every path into collections.

    Collection ids are the TopoJSON object or GDAL layer names (the file name
    for a one-layer file such as a Shapefile); a clash is resolved by
    prefixing the file name, then by a number.

    Parameters
    ----------
    paths : iterable of str or PathLike
    id_field : str, optional
        Column with the feature ids (default as :func:`pmcdt.read`).

    Returns
    -------
    dict of str to Collection

    Raises
    ------
    ValueError
        On a missing or unreadable file, or one with no polygon layer.

    Examples
    --------
    >>> load_collections(["no/such/map.json"])
    Traceback (most recent call last):
    ...
    ValueError: no/such/map.json: no such file
    """
    out: dict[str, Collection] = {}
    for p in paths:
        path = Path(p)
        layers = source_layers(path)
        if not layers:
            raise ValueError(f"{path}: no polygon layer to serve")
        stem = _slug(path.stem)
        single = len(layers) == 1
        for name in layers:
            lay = read_layer(path, name)
            kinds = {g.geom_type for g in lay.geometries if g is not None and not g.is_empty}
            if not kinds <= set(_POLYGONAL):
                log.warning("%s: layer %r skipped: not polygons (%s)", path, name, sorted(kinds))
                continue
            cid = stem if single and not is_topojson(path) else _slug(str(name))
            if cid in out:
                cid = f"{stem}-{cid}"
            base, k = cid, 2
            while cid in out:
                cid, k = f"{base}-{k}", k + 1
            out[cid] = collection_from_layer(cid, lay, _fingerprint(path, name), id_field,
                                             title=f"{name} ({path.name})" if name else path.name)
    if not out:
        raise ValueError("no polygon layer to serve")
    return out
