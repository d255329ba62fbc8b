"""Tile routes: tiled maps (a tile folder or archive of `pmcdt tiles`) served tile by tile.

==========================================  =========================================
``/collections/{id}/tiles``                 the tiling, the grid and the tiles held;
                                            with ``bbox`` the tiles that box touches
``/collections/{id}/tiles/{z}/{x}/{y}``     one tile's stream, ``application/vnd.pmcdt``
==========================================  =========================================

A bbox request is answered from the tiles: the client fetches the tiles listed and stitches
them (`pmcdt.Client.tiled_map`), which gives every feature whole and exact.
"""

from __future__ import annotations

import os
import re
import zlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route

from ..codec import MEDIA_TYPE
from ..codec.archive import MAGIC
from ..tiles.store import TileStore
from .collections import CRS84, _is_lonlat_crs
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
