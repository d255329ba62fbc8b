"""The Starlette application: OGC API Features Part 1 routes and the pmcdt map route.

Routes (all GET, HEAD too):

==========================================  =========================================
``/``                                       landing page (JSON; HTML through a hook)
``/conformance``                            conformance classes
``/api``                                    OpenAPI 3.0 document
``/collections``                            every collection
``/collections/{id}``                       one collection
``/collections/{id}/items``                 GeoJSON features (bbox, limit, offset), or
                                            the pmcdt map (``Accept``, ``f=pmcdt``)
``/collections/{id}/items/{featureId}``     one feature
``/collections/{id}/map``                   the map clipped to bbox, ``application/vnd.pmcdt``
``/collections/{id}/tiles[/{z}/{x}/{y}]``   tiled maps, tile by tile (``server/tiles.py``)
==========================================  =========================================
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import os
from collections.abc import Awaitable, Callable, Iterable
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Mount, Route

from .. import __version__
from ..codec import MEDIA_TYPE, PROFILES
from .collections import CRS84, Collection, load_collections
from .errors import ApiError, api_error, http_error, server_error
from .features import items_body, parse_bbox, parse_int, parse_limit
from .guard import HEADER_TIMEOUT, server_config
from .maps import (
    MapCache,
    MapKey,
    build_map,
    etag_of,
    level_for_zoom,
    region_of,
    start_workers,
    stop_workers,
)
from .openapi import OPENAPI_MEDIA_TYPE, openapi_document

log = logging.getLogger("pmcdt.server")

GEOJSON = "application/geo+json"
CONF = "http://www.opengis.net/spec/ogcapi-features-1/1.0/conf/"

LandingHook = Callable[[Request], "Awaitable[Response] | Response"]


# ----------------------------------------------------------------- helpers

def negotiate(accept: str | None, offered: list[str]) -> str:
    """The offered media type the ``Accept`` header prefers (the first one without it).

    Examples
    --------
    >>> negotiate("text/html,application/xhtml+xml,*/*;q=0.8", ["application/json", "text/html"])
    'text/html'
    >>> negotiate("application/vnd.pmcdt", ["application/geo+json", "application/vnd.pmcdt"])
    'application/vnd.pmcdt'
    >>> negotiate(None, ["application/geo+json", "application/vnd.pmcdt"])
    'application/geo+json'
    """
    if not accept:
        return offered[0]
    ranges = []
    for part in accept.split(","):
        fields = [f.strip() for f in part.split(";")]
        mt, q = fields[0].lower(), 1.0
        for p in fields[1:]:
            if p.startswith("q="):
                try:
                    q = float(p[2:])
                except ValueError:
                    q = 0.0
        if mt:
            ranges.append((mt, q))

    def quality(t: str) -> tuple[float, int]:
        best, spec = -1.0, -1
        major = t.split("/")[0]
        for mt, q in ranges:
            s = 2 if mt == t else 1 if mt == f"{major}/*" else 0 if mt == "*/*" else -1
            if s > spec:
                best, spec = q, s
        return best, spec

    # Highest q wins; among equal q the earlier offer (the server's default order).
    scored = [(quality(t)[0], t) for t in offered]
    best_q = max(q for q, _t in scored)
    if best_q > 0:
        return next(t for q, t in scored if q == best_q)
    return offered[0]


def _check_params(request: Request, allowed: Iterable[str]) -> None:
    """400 on query parameters the route does not define (OGC /req/core/query-param-unknown)."""
    allowed = set(allowed)
    unknown = [k for k in request.query_params if k not in allowed]
    if unknown:
        raise ApiError(400, f"unknown query parameter(s) {', '.join(sorted(unknown))} "
                            f"(allowed: {', '.join(sorted(allowed))})")


def _level_params(request: Request, profile: str
                  ) -> tuple[int | None, int | None, int | None]:
    """``level=K``, ``from=K`` and ``zoom=Z`` of a map request (docs/levels.md), None when
    absent."""
    out = []
    for name in ("level", "from", "zoom"):
        text = request.query_params.get(name)
        if text is not None and not (text.isdigit() and len(text) < 3 + (name != "zoom")):
            what = "a zoom (0 to 99)" if name == "zoom" else "a level number (0 = the coarsest)"
            raise ApiError(400, f"{name}={text!r} is not {what}")
        out.append(None if text is None else int(text))
    if out != [None, None, None] and profile != "compact":
        raise ApiError(400, "level=, from= and zoom= serve progressive streams, compact "
                            "profile only")
    if out[0] is not None and out[2] is not None:
        raise ApiError(400, "give level= or zoom= (which names a level), not both")
    return out[0], out[1], out[2]


def _level_slice(data: bytes, level: int | None, start: int | None, zoom: int | None,
                 c: Collection, key: MapKey) -> tuple[bytes, str]:
    """The levels a request asks for, cut from the progressive stream of every level."""
    from ..codec.progressive import level_stream, refinement_stream, split_stream

    tolerances = split_stream(data)["tolerances"]
    held = len(tolerances)
    if zoom is not None:
        level = level_for_zoom(tolerances, c, key.region, zoom)
        start = None if start is None else min(start, level)
    top = held - 1 if level is None else level
    if top >= held or (start is not None and start > top):
        raise ApiError(400, f"this map has levels 0 to {held - 1}; asked for "
                            f"{'level=' + str(level) if level is not None else ''}"
                            f"{' from=' + str(start) if start is not None else ''}")
    body = level_stream(data, top) if start is None else refinement_stream(data, start, top)
    return body, str(held)


def _base(request: Request) -> str:
    return str(request.base_url).rstrip("/")


def _json(doc: Any, media_type: str = "application/json", status: int = 200) -> Response:
    return Response(json.dumps(doc, separators=(",", ":")), status_code=status,
                    media_type=media_type)


def _crs_uri(crs: str | None) -> str | None:
    if crs is None:
        return None
    if crs in ("OGC:CRS84", "EPSG:4326"):
        return CRS84 if crs == "OGC:CRS84" else "http://www.opengis.net/def/crs/EPSG/0/4326"
    if crs.startswith("EPSG:"):
        return f"http://www.opengis.net/def/crs/EPSG/0/{crs[5:]}"
    return crs


def _etag_matches(request: Request, etag: str) -> bool:
    inm = request.headers.get("if-none-match")
    if not inm:
        return False
    tags = [t.strip() for t in inm.split(",")]
    return "*" in tags or any(t.removeprefix("W/") == etag for t in tags)


# ----------------------------------------------------------------- the app

class Server:
    """The route handlers over a set of collections (one instance per app)."""

    def __init__(self, collections: dict[str, Collection], maps: MapCache,
                 landing_html: LandingHook | None = None):
        self.collections = collections
        self.maps = maps
        self.landing_html = landing_html
        from .tiles import TiledCollections

        self.tiled = TiledCollections({})  # the tiled maps (create_app fills it)

    # -- capabilities
    def conformance_classes(self) -> list[str]:
        # No "html" class even with the viewer hook: that class needs every
        # resource in HTML, and only the landing page is.
        return [CONF + "core", CONF + "geojson", CONF + "oas30"]

    async def landing(self, request: Request) -> Response:
        _check_params(request, {"f"})
        f = request.query_params.get("f")
        formats = ["json"] + (["html"] if self.landing_html is not None else [])
        if f is not None and f not in formats:
            raise ApiError(400, f"unknown f={f!r} for the landing page (use {formats})")
        if self.landing_html is not None and (
                f == "html" or (f is None and negotiate(request.headers.get("accept"),
                                                        ["application/json", "text/html"])
                                == "text/html")):
            r = self.landing_html(request)
            return await r if asyncio.iscoroutine(r) else r  # type: ignore[return-value]
        b = _base(request)
        links = [
            {"href": f"{b}/", "rel": "self", "type": "application/json", "title": "this document"},
            {"href": f"{b}/api", "rel": "service-desc", "type": OPENAPI_MEDIA_TYPE,
             "title": "the API definition (OpenAPI 3.0)"},
            {"href": f"{b}/conformance", "rel": "conformance", "type": "application/json",
             "title": "conformance classes"},
            {"href": f"{b}/collections", "rel": "data", "type": "application/json",
             "title": "the collections"},
        ]
        if self.landing_html is not None:
            links.append({"href": f"{b}/?f=html", "rel": "alternate", "type": "text/html",
                          "title": "the map viewer"})
        return _json({"title": "pmcdt map server",
                      "description": "Planar maps as OGC API Features and as pmcdt streams "
                                     "(conforming Delaunay triangulations)",
                      "links": links})

    async def conformance(self, request: Request) -> Response:
        _check_params(request, {"f"})
        self._only_json(request)
        return _json({"conformsTo": self.conformance_classes()})

    async def api(self, request: Request) -> Response:
        _check_params(request, {"f"})
        self._only_json(request)
        doc = openapi_document(_base(request), [*self.collections, *self.tiled.ids()],
                               __version__,
                               html=self.landing_html is not None)
        doc["paths"].update(getattr(self, "extra_paths", {}))
        return _json(doc, media_type=OPENAPI_MEDIA_TYPE)

    def _only_json(self, request: Request) -> None:
        f = request.query_params.get("f")
        if f is not None and f != "json":
            raise ApiError(400, f"unknown f={f!r} for {request.url.path} (use json)")

    def _collection(self, cid: str) -> Collection:
        c = self.collections.get(cid)
        if c is None:
            raise ApiError(404, f"no collection {cid!r} (collections: "
                                f"{', '.join([*self.collections, *self.tiled.ids()])})")
        return c

    async def _collection_for(self, request: Request) -> Collection:
        """The collection of a data request; of a tiled map, the features stitched from the
        tiles its bbox touches (server/tiles.py)."""
        cid = request.path_params["cid"]
        if cid not in self.tiled:
            return self._collection(cid)
        bbox = parse_bbox(request.query_params.get("bbox"),
                          geographic=self.tiled.is_crs84(cid))
        return await run_in_threadpool(self.tiled.collection, cid, bbox)

    def collection_doc(self, c: Collection, b: str) -> dict:
        u = f"{b}/collections/{c.id}"
        desc = f"{len(c)} features from {c.source}"
        if c.notes:
            desc += "; " + "; ".join(c.notes)
        doc = {
            "id": c.id, "title": c.title, "description": desc,
            "links": [
                {"href": u, "rel": "self", "type": "application/json", "title": c.title},
                {"href": f"{u}/items", "rel": "items", "type": GEOJSON,
                 "title": "features (GeoJSON)"},
                {"href": f"{u}/map", "rel": "items", "type": MEDIA_TYPE,
                 "title": "the planar map as a pmcdt stream (clip with bbox)"},
            ],
            "itemType": "feature",
            "extent": {"spatial": {"bbox": [list(c.extent84)],
                                   "crs": CRS84 if c.crs84 else _crs_uri(c.crs)}},
        }
        if c.crs84:
            doc["crs"] = [CRS84]
        # storageCrs is a Part 2 member that clients (GDAL) take as an offer to
        # serve that CRS, which only CRS84 is here; a projected source's CRS is
        # named in "pmcdt:sourceCrs" (the pmcdt stream is in it).
        if c.crs84:
            doc["storageCrs"] = CRS84
        source = _crs_uri(c.crs)
        if source is not None and not c.lonlat:
            doc["pmcdt:sourceCrs"] = source
        return doc

    async def collections_list(self, request: Request) -> Response:
        _check_params(request, {"f"})
        self._only_json(request)
        b = _base(request)
        return _json({"links": [{"href": f"{b}/collections", "rel": "self",
                                 "type": "application/json", "title": "the collections"}],
                      "collections": [self.collection_doc(c, b)
                                      for c in self.collections.values()]
                      + [self.tiled.doc(cid, b) for cid in self.tiled.ids()]})

    async def collection(self, request: Request) -> Response:
        _check_params(request, {"f"})
        self._only_json(request)
        cid = request.path_params["cid"]
        if cid in self.tiled:
            return _json(self.tiled.doc(cid, _base(request)))
        return _json(self.collection_doc(self._collection(cid), _base(request)))

    # -- data
    async def items(self, request: Request) -> Response:
        c = await self._collection_for(request)
        q = request.query_params
        reserved = {"bbox", "limit", "offset", "f", "datetime", "profile", "crs", "bbox-crs"}
        _check_params(request, reserved | set(c.columns))
        self._check_crs(request, c)
        f = q.get("f")
        if f is None:
            kind = negotiate(request.headers.get("accept"), [GEOJSON, "application/json",
                                                             MEDIA_TYPE])
        elif f in ("json", "geojson"):
            kind = GEOJSON
        elif f == "pmcdt":
            kind = MEDIA_TYPE
        else:
            raise ApiError(400, f"unknown f={f!r} for items (use json, geojson or pmcdt)")
        bbox = parse_bbox(q.get("bbox"), geographic=c.crs84)
        if kind == MEDIA_TYPE:
            return await self._map_response(request, c, bbox)
        limit = parse_limit(q.get("limit"))
        offset = parse_int("offset", q.get("offset"), 0, 0)
        filters = {k: v for k, v in q.items() if k not in reserved}
        base = f"{_base(request)}/collections/{c.id}/items"
        keep = {k: v for k, v in q.items() if k not in ("limit", "offset")}
        body = items_body(c, base, keep, bbox, limit, offset, filters)
        return Response(body, media_type=GEOJSON, headers=self._content_crs(c))

    def _check_crs(self, request: Request, c: Collection) -> None:
        """``crs`` / ``bbox-crs`` (clients that read ``storageCrs`` send them): CRS84 only."""
        for name in ("crs", "bbox-crs"):
            v = request.query_params.get(name)
            if v is not None and (not c.crs84 or v.strip("<>[]") not in (CRS84, "OGC:CRS84")):
                raise ApiError(400, f"{name}={v!r} is not supported: items are served in "
                                    f"{CRS84 if c.crs84 else 'the source coordinates'} only")

    def _content_crs(self, c: Collection) -> dict[str, str]:
        return {"Content-Crs": f"<{CRS84}>"} if c.crs84 else {}

    async def feature(self, request: Request) -> Response:
        _check_params(request, {"f", "crs"})
        f = request.query_params.get("f")
        if f is not None and f not in ("json", "geojson"):
            raise ApiError(400, f"unknown f={f!r} for a feature (use json or geojson)")
        c = await self._collection_for(request)
        self._check_crs(request, c)
        fid = request.path_params["fid"]
        k = c.index_of.get(fid)
        if k is None:
            raise ApiError(404, f"collection {c.id!r} has no feature {fid!r}")
        u = f"{_base(request)}/collections/{c.id}"
        links = [{"href": f"{u}/items/{fid}", "rel": "self", "type": GEOJSON},
                 {"href": u, "rel": "collection", "type": "application/json"}]
        body = c.feature(k)[:-1] + b',"links":' + json.dumps(links).encode() + b"}"
        return Response(body, media_type=GEOJSON, headers=self._content_crs(c))

    async def map(self, request: Request) -> Response:
        c = await self._collection_for(request)
        _check_params(request, {"bbox", "f", "profile", "level", "from", "zoom"})
        f = request.query_params.get("f")
        if f is not None and f != "pmcdt":
            raise ApiError(400, f"unknown f={f!r} for a map (only pmcdt)")
        bbox = parse_bbox(request.query_params.get("bbox"), geographic=c.crs84)
        return await self._map_response(request, c, bbox)

    async def _map_response(self, request: Request, c: Collection,
                            bbox: tuple[float, float, float, float] | None) -> Response:
        profile = request.query_params.get("profile", "compact")
        if profile not in PROFILES:
            raise ApiError(400, f"unknown profile {profile!r} (use {', '.join(PROFILES)})")
        level, start, zoom = _level_params(request, profile)
        key = MapKey(c.id, region_of(c, bbox), profile,
                     progressive=(level, start, zoom) != (None, None, None))
        etag = etag_of(c, key)
        if key.progressive:  # one stream of the levels, answered in slices
            etag = etag[:-1] + f"-{level}-{start}-{zoom}" + '"'
        headers = {"ETag": etag, "Cache-Control": "no-cache", "Vary": "Accept"}
        if _etag_matches(request, etag):
            return Response(status_code=304, headers=headers)
        if c.id in self.tiled:  # stitched from tiles: the stitched collections are cached
            r = await run_in_threadpool(build_map, c, key, self.maps.verify)
        else:
            r = await self.maps.get(key)
        headers["Pmcdt-Features"] = str(r.features)
        headers["Pmcdt-Dropped"] = str(r.dropped)
        if r.data is None:
            return Response(status_code=204, headers=headers)
        data = r.data
        if key.progressive:
            data, headers["Pmcdt-Levels"] = _level_slice(data, level, start, zoom, c, key)
        return Response(data, media_type=MEDIA_TYPE, headers=headers)


def create_app(sources: Iterable[str | os.PathLike] | dict[str, Collection], *,
               landing_html: LandingHook | None = None,
               static_dir: str | os.PathLike | None = None, verify: bool = True,
               precompute: bool = True, cache_bytes: int = 256 << 20, workers: int = 0,
               max_queue: int | None = None) -> Starlette:
    """The ASGI application serving maps as OGC API Features collections and pmcdt streams.

    Parameters
    ----------
    sources : iterable of paths, or dict of str to Collection
        GIS files (each polygon layer, each TopoJSON object, becomes a
        collection), or collections already loaded with
        :func:`pmcdt.server.collections.load_collections`.
    landing_html : callable, optional
        ``f(request) -> Response`` (sync or async) answering ``/`` for clients
        that prefer HTML (``Accept: text/html``, ``f=html``): the viewer's hook.
    static_dir : path, optional
        Served at ``/static`` (the browser decoder, the viewer's assets).
    verify : bool
        Have the encoder check each stream by decoding it (default True).
    precompute : bool
        Encode every whole map (no bbox) in the background at startup.
    cache_bytes : int
        Size of the encoded-map LRU cache.
    workers : int
        Worker processes for the encodes (forked at startup, so that CPU-bound encodes never
        stall the event loop); 0: threads of this process.
    max_queue : int, optional
        Encodes waiting for a worker beyond which requests get 503 with ``Retry-After``
        (default: 4 per worker).

    Returns
    -------
    starlette.applications.Starlette

    Examples
    --------
    >>> from starlette.testclient import TestClient
    >>> from pmcdt.cli import demo_map_path
    >>> app = create_app([demo_map_path()], precompute=False)
    >>> with TestClient(app) as client:
    ...     [c["id"] for c in client.get("/collections").json()["collections"]]
    ['nl_features', 'gm_features']
    """
    from .tiles import is_tiled, load_tilesets, tile_openapi_paths, tile_routes

    tiled: list = []
    if not isinstance(sources, dict):
        sources = list(sources)
        tiled = [p for p in sources if is_tiled(p)]  # tile folders and archives (tiles.py)
        sources = [p for p in sources if p not in tiled]
    collections = sources if isinstance(sources, dict) else (
        load_collections(sources) if sources or not tiled else {})
    maps = MapCache(collections, max_bytes=cache_bytes, verify=verify,
                    max_builds=workers or None, max_queue=max_queue)
    srv = Server(collections, maps, landing_html)

    @asynccontextmanager
    async def lifespan(app: Starlette):
        if workers:
            maps.executor = start_workers(collections, workers)
        task = asyncio.create_task(_precompute(maps, list(collections))) if precompute else None
        yield
        if task is not None:
            task.cancel()
        if maps.executor is not None:
            stop_workers(maps.executor)
            maps.executor = None

    routes = [
        Route("/", _guard(srv.landing)),
        Route("/conformance", _guard(srv.conformance)),
        Route("/api", _guard(srv.api)),
        Route("/collections", _guard(srv.collections_list)),
        Route("/collections/{cid}", _guard(srv.collection)),
        Route("/collections/{cid}/items", _guard(srv.items)),
        Route("/collections/{cid}/items/{fid}", _guard(srv.feature)),
        Route("/collections/{cid}/map", _guard(srv.map)),
    ]
    if tiled:
        tilesets = load_tilesets(tiled)
        srv.tiled.tilesets.update(tilesets)
        routes += tile_routes(tilesets, _guard)
        srv.extra_paths = tile_openapi_paths()
    if static_dir is not None:
        from starlette.staticfiles import StaticFiles

        routes.append(Mount("/static", StaticFiles(directory=str(static_dir)), name="static"))
    # Handler errors are answered by _guard; these answer the router's (404, 405) and
    # anything the static files raise.
    app = Starlette(routes=routes, lifespan=lifespan, exception_handlers={
        HTTPException: http_error, Exception: server_error})
    app.state.collections = collections
    app.state.maps = maps
    app.state.server = srv
    return app


def _guard(handler: Callable[[Request], Awaitable[Response]]):
    """Errors of a handler as JSON responses, here rather than in Starlette's outer
    error middleware (which re-raises, and the client may see a reset connection)."""
    async def endpoint(request: Request) -> Response:
        try:
            return _conditional(request, await handler(request))
        except ApiError as e:
            return await api_error(request, e)
        except Exception as e:
            return await server_error(request, e)

    endpoint.__name__ = getattr(handler, "__name__", "endpoint")
    return endpoint


def _conditional(request: Request, response: Response) -> Response:
    """A 200 answer gets an ETag (weak, of its body, when the handler set none); a GET or HEAD
    whose ``If-None-Match`` matches it, or is ``*`` (the resource exists), gets 304."""
    if response.status_code != 200 or not isinstance(getattr(response, "body", None), bytes):
        return response
    etag = response.headers.get("etag")
    if etag is None:
        etag = 'W/"' + hashlib.sha1(response.body).hexdigest()[:24] + '"'
        response.headers["ETag"] = etag
    if request.method in ("GET", "HEAD") and _etag_matches(request, etag.removeprefix("W/")):
        keep = {k: v for k, v in response.headers.items()
                if k.lower() in ("etag", "cache-control", "vary", "content-crs")}
        return Response(status_code=304, headers=keep)
    return response


async def _precompute(maps: MapCache, ids: list[str]) -> None:
    """Encode the whole maps one after the other (requests meanwhile join these builds)."""
    for cid in ids:
        try:
            await maps.get(MapKey(cid, None, "compact"))
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("precomputing the whole map of %s failed", cid)


def serve(paths: Iterable[str | os.PathLike], host: str = "127.0.0.1", port: int = 8000,
          access_log: bool = False, workers: int | None = None,
          header_timeout: float = HEADER_TIMEOUT, **options: Any) -> None:
    """Load the sources and run the server with uvicorn until interrupted.

    ``options`` go to :func:`create_app`; `workers` encode processes (default: one per CPU);
    a client has `header_timeout` seconds to send each request head.  The access log is off by
    default (it costs about a tenth of the throughput under load).
    """
    import uvicorn

    logging.basicConfig(level=logging.INFO, format="%(levelname)s: %(name)s: %(message)s")
    from .viewer import viewer_options  # the viewer page at / for browsers, /static

    workers = max(1, os.cpu_count() or 1) if workers is None else workers
    app = create_app([Path(p) for p in paths], workers=workers,
                     **{**viewer_options(), **options})
    for c in app.state.collections.values():
        log.info("collection %s: %d features (%s)", c.id, len(c), c.source)
    try:
        uvicorn.Server(server_config(app, host, port, header_timeout, log_level="info",
                                     access_log=access_log)).run()
    except KeyboardInterrupt:  # uvicorn re-raises Ctrl-C once it has shut down, as uvicorn.run
        pass
