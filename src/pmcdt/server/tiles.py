"""Tile routes: tiled maps (a tile folder or archive of `pmcdt tiles`) served tile by tile.

==========================================  =========================================
``/collections/{id}/tiles``                 the tiling, the grid and the tiles held;
                                            with ``bbox`` the tiles that box touches
``/collections/{id}/tiles/{z}/{x}/{y}``     one tile's stream, ``application/vnd.pmcdt``
==========================================  =========================================

A bbox request is answered from the tiles: the client fetches the tiles listed and stitches
them (`pmcdt.Client.tiled_map`), which gives every feature whole and exact.  A tiled map is
also a collection like the others (`TiledCollections`): listed in ``/collections``, and its
``items?bbox=`` and ``map?bbox=`` are answered from the features stitched from the tiles that
bbox touches (and the neighbours those features go on into), never from the whole map.
"""

from __future__ import annotations

import hashlib
import os
import re
import threading
import zlib
from collections import OrderedDict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route

from ..codec import MEDIA_TYPE
from ..codec.archive import MAGIC
from ..tiles.stitch import StitchError, stitch_around
from ..tiles.store import TileStore
from .collections import CRS84, Collection, _is_lonlat_crs
from .errors import ApiError
from .features import parse_bbox


def is_tiled(path: str | os.PathLike) -> bool:
    """Whether a path is a tile archive or a tile folder (rather than a GIS file)."""
    p = Path(path)
    if p.is_dir():
        return (p / "tiles.json").is_file()
    if p.is_file():
        with open(p, "rb") as fh:
            return fh.read(len(MAGIC)) == MAGIC
    return False


def load_tilesets(paths: Iterable[str | os.PathLike]) -> dict[str, TileStore]:
    """Tile stores by collection id (the file or folder name)."""
    out: dict[str, TileStore] = {}
    for p in paths:
        store = TileStore(p)
        base = re.sub(r"[^A-Za-z0-9_-]+", "_", Path(p).stem) or "tiles"
        cid, n = base, 1
        while cid in out:
            n += 1
            cid = f"{base}_{n}"
        out[cid] = store
    return out


def tileset_doc(cid: str, store: TileStore, base: str) -> dict:
    """A tiled map's entry in ``/collections``: its extent (CRS84 when the grid is lon/lat)
    and a ``tiles`` link, by which a client (the viewer) knows to fetch it tile by tile."""
    u = f"{base}/collections/{cid}"
    g = store.metadata["grid"]
    boxes = np.asarray([store.tiling.box(x, y) for _z, x, y in store.tiles()], dtype=np.float64)
    o, sc = np.asarray(g["origin"], np.float64), np.asarray(g["scale"], np.float64)
    lo, hi = (boxes[:, :2].min(axis=0) * sc + o, boxes[:, 2:].max(axis=0) * sc + o) \
        if len(boxes) else (o, o)
    crs = g.get("crs")
    lonlat = crs is not None and _is_lonlat_crs(crs)
    doc = {"id": cid, "title": store.path.name,
           "description": f"a tiled map of {len(store.tiles())} tiles ({store.path.name})",
           "links": [{"href": f"{u}/tiles", "rel": "tiles", "type": "application/json",
                      "title": "the tiles"}],
           "itemType": "feature",
           "extent": {"spatial": {
               "bbox": [[float(min(lo[0], hi[0])), float(min(lo[1], hi[1])),
                         float(max(lo[0], hi[0])), float(max(lo[1], hi[1]))]],
               "crs": CRS84 if lonlat else crs}}}
    if lonlat:
        doc["crs"] = [CRS84]
    return doc


class TiledCollections:
    """Tiled maps as collections: their documents, and per bbox the `Collection` of the
    features stitched from the tiles it touches (the last few kept).

    Parameters
    ----------
    tilesets : dict of str to TileStore
    keep : int
        How many stitched collections to keep (a page of items after another reuses one).
    """

    def __init__(self, tilesets: dict[str, TileStore], keep: int = 8):
        self.tilesets = tilesets
        self.keep = keep
        self._stitched: OrderedDict[tuple, Collection] = OrderedDict()
        self._lock = threading.Lock()

    def __contains__(self, cid: object) -> bool:
        return cid in self.tilesets

    def ids(self) -> list[str]:
        return list(self.tilesets)

    def crs(self, cid: str) -> str | None:
        return self.tilesets[cid].metadata["grid"].get("crs")

    def is_crs84(self, cid: str) -> bool:
        """Whether items are served in CRS84 (else in the map's own unknown coordinates)."""
        return self.crs(cid) is not None

    def doc(self, cid: str, b: str) -> dict[str, Any]:
        """The collection document of a tiled map: `tileset_doc` with its items and map."""
        doc = tileset_doc(cid, self.tilesets[cid], b)
        u = f"{b}/collections/{cid}"
        doc["description"] += (": items and maps are stitched from the tiles a bbox "
                               "touches")
        doc["links"] = [
            {"href": u, "rel": "self", "type": "application/json", "title": cid},
            {"href": f"{u}/items", "rel": "items", "type": "application/geo+json",
             "title": "features (GeoJSON), stitched from the tiles"},
            {"href": f"{u}/map", "rel": "items", "type": MEDIA_TYPE,
             "title": "the planar map as a pmcdt stream (clip with bbox)"},
            *doc["links"]]
        return doc

    def map_box(self, cid: str, bbox84: tuple[float, float, float, float] | None):
        """A request's bbox (CRS84) in the map's CRS; None stays None (every tile)."""
        crs = self.crs(cid)
        if bbox84 is None or crs is None or _is_lonlat_crs(crs):
            return bbox84
        import pyproj

        tr = pyproj.Transformer.from_crs("OGC:CRS84", crs, always_xy=True)
        box = tr.transform_bounds(*bbox84)
        if not np.isfinite(box).all():
            raise ApiError(400, f"bbox {list(bbox84)} lies outside the area of collection "
                                f"{cid!r}'s CRS")
        return box

    def collection(self, cid: str, bbox84: tuple[float, float, float, float] | None
                   ) -> Collection:
        """The features of the tiles a bbox (CRS84) touches, whole: stitched from those tiles
        and the neighbours the features go on into, on the tiled map's grid."""
        s = self.tilesets[cid]
        first = s.covering(self.map_box(cid, bbox84))
        key = (cid, tuple(first))
        with self._lock:
            if key in self._stitched:
                self._stitched.move_to_end(key)
                return self._stitched[key]
        try:
            st, wanted = stitch_around(s.decoded, first, s.tiles())
        except (StitchError, ValueError) as e:
            raise ApiError(500, f"the tiles of collection {cid!r} do not stitch: {e}",
                           "TilesDoNotStitch") from None
        c = _stitched_collection(cid, s, st, sorted(wanted, key=_order), key)
        with self._lock:
            self._stitched[key] = c
            while len(self._stitched) > self.keep:
                self._stitched.popitem(last=False)
        return c


def _order(fid: Any) -> tuple[str, Any]:
    """Ids of mixed types in one order (numbers before text)."""
    return (type(fid).__name__, fid)


def _stitched_collection(cid: str, s: TileStore, st, ids: list, key: tuple) -> Collection:
    """A `Collection` of stitched features (grid geometries exact, on the tiles' grid)."""
    g = s.metadata["grid"]
    crs = g.get("crs")
    geoms_grid = np.empty(len(ids), dtype=object)
    geoms_grid[:] = [st.feature(f) for f in ids]
    o, sc = np.asarray(g["origin"], np.float64), np.asarray(g["scale"], np.float64)
    geoms_crs = shapely.transform(geoms_grid, lambda c: c * sc + o) if len(ids) else geoms_grid
    if crs is None or _is_lonlat_crs(crs):
        geoms84 = geoms_crs
    else:
        import pyproj

        tr = pyproj.Transformer.from_crs(crs, "OGC:CRS84", always_xy=True)
        geoms84 = shapely.transform(geoms_crs, lambda c: np.column_stack(tr.transform(
            c[:, 0], c[:, 1])))
    names = list(dict.fromkeys(k for f in ids for k in st.properties[f]))
    columns = {}
    for n in names:
        col = np.empty(len(ids), dtype=object)
        col[:] = [st.properties[f].get(n) for f in ids]
        columns[n] = col
    id_arr = np.empty(len(ids), dtype=object)
    id_arr[:] = ids
    st_ = os.stat(s.path)
    finger = hashlib.sha1(f"{Path(s.path).resolve()}|{st_.st_size}|{st_.st_mtime_ns}|"
                          f"{key}".encode()).hexdigest()[:16]
    return Collection(id=cid, title=cid, source=f"tiles of {s.path.name}", ids=id_arr,
                      columns=columns, geoms84=geoms84, crs84=crs is not None, crs=crs,
                      grid_origin=tuple(g["origin"]), grid_scale=tuple(g["scale"]),
                      geoms_grid=geoms_grid, fingerprint=finger,
                      lonlat=crs is not None and _is_lonlat_crs(crs))


def tile_routes(tilesets: dict[str, TileStore], guard) -> list[Route]:
    """The routes of the tiled collections (`guard` turns errors into JSON answers)."""

    def store_of(request: Request) -> tuple[str, TileStore]:
        cid = request.path_params["cid"]
        if cid not in tilesets:
            raise ApiError(404, f"no tiled collection {cid!r} (tiled: {sorted(tilesets)})")
        return cid, tilesets[cid]

    async def tileset(request: Request) -> Response:
        cid, s = store_of(request)
        unknown = set(request.query_params) - {"bbox", "f"}
        if unknown:
            raise ApiError(400, f"unknown parameters {sorted(unknown)} (allowed: bbox)")
        raw = request.query_params.get("bbox")
        bbox = parse_bbox(raw, geographic=False) if raw is not None else None
        base = str(request.base_url).rstrip("/") + f"/collections/{cid}/tiles"
        held = s.covering(bbox)
        return JSONResponse({
            "id": cid, "tiling": s.metadata["tiling"], "grid": s.metadata["grid"],
            "numberOfTiles": len(s.tiles()),
            "tiles": [{"z": z, "x": x, "y": y, "href": f"{base}/{z}/{x}/{y}"}
                      for z, x, y in held],
            "links": [{"href": base + "/{z}/{x}/{y}", "rel": "item", "templated": True,
                       "type": MEDIA_TYPE}]})

    async def tile(request: Request) -> Response:
        cid, s = store_of(request)
        try:
            z, x, y = (int(request.path_params[k]) for k in ("z", "x", "y"))
        except ValueError:
            raise ApiError(400, "z, x and y must be integers") from None
        data = s.tile(z, x, y)
        if data is None:
            raise ApiError(404, f"collection {cid!r} has no tile {z}/{x}/{y}")
        etag = f'"{zlib.crc32(data):08x}-{len(data)}"'
        headers = {"ETag": etag, "Cache-Control": "no-cache"}
        if etag in request.headers.get("if-none-match", ""):
            return Response(status_code=304, headers=headers)
        return Response(data, media_type=MEDIA_TYPE, headers=headers)

    return [Route("/collections/{cid}/tiles", guard(tileset)),
            Route("/collections/{cid}/tiles/{z}/{x}/{y}", guard(tile))]


def tile_openapi_paths() -> dict:
    """The OpenAPI path items of the tile routes."""
    err = {"$ref": "#/components/responses/Error"}
    cid = {"$ref": "#/components/parameters/collectionId"}
    idx = [{"name": k, "in": "path", "required": True, "schema": {"type": "integer",
                                                                  "minimum": 0}}
           for k in ("z", "x", "y")]
    bbox = {"name": "bbox", "in": "query", "required": False, "style": "form",
            "explode": False, "schema": {"type": "array", "items": {"type": "number"},
                                         "minItems": 4, "maxItems": 4},
            "description": "xmin,ymin,xmax,ymax in the tiled map's own CRS"}
    return {
        "/collections/{collectionId}/tiles": {"get": {
            "summary": "The tiling, the grid and the tiles held (those a bbox touches)",
            "operationId": "getTileSet", "tags": ["Tiles"], "parameters": [cid, bbox],
            "responses": {"200": {"description": "The tile set", "content": {
                "application/json": {"schema": {"type": "object"}}}},
                "400": err, "404": err}}},
        "/collections/{collectionId}/tiles/{z}/{x}/{y}": {"get": {
            "summary": "One tile's pmcdt stream", "operationId": "getTile", "tags": ["Tiles"],
            "parameters": [cid, *idx],
            "responses": {"200": {"description": "The tile", "content": {
                MEDIA_TYPE: {"schema": {"type": "string", "format": "binary"}}}},
                "304": {"description": "Not modified"}, "400": err, "404": err}}},
    }
