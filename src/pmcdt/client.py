"""Python client of a pmcdt map server (``pmcdt serve``): collections, items, maps.

Maps come as pmcdt streams and are decoded here
(:func:`pmcdt.codec.decode`), so the client gets a valid planar partition by
construction.  Streams are kept in a small LRU cache with their ETags; a
repeated request sends ``If-None-Match`` and a 304 answer costs neither
transfer nor encoding.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

from .codec import MEDIA_TYPE, DecodedMap, decode
from .extras import need


class ClientError(Exception):
    """An error answer of the server (4xx/5xx), with its JSON ``code`` and ``description``.

    Attributes
    ----------
    status : int
    code : str
    description : str
    """

    def __init__(self, status: int, code: str, description: str, url: str):
        super().__init__(f"{status} {code}: {description} ({url})")
        self.status, self.code, self.description, self.url = status, code, description, url


def _bbox_param(bbox: Sequence[float] | None) -> dict[str, str]:
    if bbox is None:
        return {}
    vals = [float(v) for v in bbox]
    if len(vals) != 4:
        raise ValueError(f"bbox must be (xmin, ymin, xmax, ymax), got {bbox!r}")
    return {"bbox": ",".join(repr(v) for v in vals)}


class Client:
    """A client of a pmcdt map server.

    Parameters
    ----------
    url : str
        The server's landing page, e.g. ``"http://127.0.0.1:8000"``.
    timeout : float
        Seconds per request.
    cache_size : int
        Map streams kept with their ETags (0: no cache, no ``If-None-Match``).

    Attributes
    ----------
    stats : dict
        ``requests``, ``not_modified`` (304 answers), ``bytes`` received.

    Examples
    --------
    >>> Client("http://127.0.0.1:8000/").url                  # no request is made yet
    'http://127.0.0.1:8000'
    >>> client = Client("http://127.0.0.1:8000")            # doctest: +SKIP
    >>> [c["id"] for c in client.collections()]              # doctest: +SKIP
    ['counties', 'states', 'nation']
    >>> m = client.map("states", bbox=(-80, 35, -70, 45))    # doctest: +SKIP
    >>> m.to_geodataframe().plot()                           # doctest: +SKIP
    """

    def __init__(self, url: str, timeout: float = 60.0, cache_size: int = 32):
        from . import __version__

        httpx = need("httpx", "client", "pmcdt.Client")

        self.url = url.rstrip("/")
        self.cache_size = int(cache_size)
        self._http = httpx.Client(timeout=timeout, headers={"User-Agent": f"pmcdt/{__version__}"})
        self._cache: OrderedDict[tuple, tuple[str, bytes]] = OrderedDict()
        self.stats = {"requests": 0, "not_modified": 0, "bytes": 0}

    # -- plumbing
    def close(self) -> None:
        """Close the HTTP connections."""
        self._http.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _get(self, path: str, params: dict[str, str] | None = None,
             headers: dict[str, str] | None = None):
        url = path if path.startswith("http") else f"{self.url}{path}"
        r = self._http.get(url, params=params, headers=headers)
        self.stats["requests"] += 1
        self.stats["bytes"] += len(r.content)
        if r.status_code >= 400:
            try:
                body = r.json()
                code, desc = str(body.get("code")), str(body.get("description"))
            except ValueError:
                code, desc = "Error", r.text[:200]
            raise ClientError(r.status_code, code, desc, str(r.url))
        return r

    def _json(self, path: str, params: dict[str, str] | None = None) -> Any:
        return self._get(path, params, {"Accept": "application/json"}).json()

    # -- OGC API Features
    def landing(self) -> dict:
        """The landing page (JSON)."""
        return self._json("/")

    def collections(self) -> list[dict]:
        """The collections, as the server describes them (``id``, ``title``, ``extent``, ...)."""
        return self._json("/collections")["collections"]

    def collection(self, collection: str) -> dict:
        """One collection's description."""
        return self._json(f"/collections/{collection}")

    def items(self, collection: str, bbox: Sequence[float] | None = None,
              limit: int | None = None, offset: int | None = None, all_pages: bool = False,
              **properties: Any) -> dict:
        """Features as a GeoJSON FeatureCollection (a dict).

        Parameters
        ----------
        collection : str
        bbox : (xmin, ymin, xmax, ymax), optional
            In CRS84 (lon/lat).
        limit, offset : int, optional
            One page; the server clamps ``limit`` to its maximum.
        all_pages : bool
            Follow the ``next`` links and return every matching feature.
        **properties
            Property filters (equality of the value's text).
        """
        params = _bbox_param(bbox) | {k: str(v) for k, v in properties.items()}
        if limit is not None:
            params["limit"] = str(int(limit))
        if offset is not None:
            params["offset"] = str(int(offset))
        headers = {"Accept": "application/geo+json"}
        page = self._get(f"/collections/{collection}/items", params, headers).json()
        if not all_pages:
            return page
        features = list(page["features"])
        while True:
            nxt = next((lk["href"] for lk in page.get("links", []) if lk.get("rel") == "next"),
                       None)
            if nxt is None:
                break
            page = self._get(nxt, None, headers).json()
            features += page["features"]
        return {"type": "FeatureCollection", "features": features,
                "numberMatched": page.get("numberMatched", len(features)),
                "numberReturned": len(features)}

    def item(self, collection: str, feature_id: Any) -> dict:
        """One feature (GeoJSON dict)."""
        return self._get(f"/collections/{collection}/items/{feature_id}", None,
                         {"Accept": "application/geo+json"}).json()

    # -- pmcdt
    def map_bytes(self, collection: str, bbox: Sequence[float] | None = None,
                  profile: str = "compact", level: int | None = None,
                  start: int | None = None) -> bytes | None:
        """The pmcdt stream of a collection's map clipped to ``bbox`` (None: nothing there).

        ``level=K``: the progressive stream cut to levels 0 to K (0 the coarsest);
        ``start=K``: only the refinements from level K on (the server's ``from=K``).
        Revalidates a cached stream with ``If-None-Match``; a 304 answer
        returns the cached bytes.
        """
        params = _bbox_param(bbox)
        if profile != "compact":
            params["profile"] = profile
        for name, v in (("level", level), ("from", start)):
            if v is not None:
                params[name] = str(int(v))
        key = (collection, tuple(sorted(params.items())))
        headers = {"Accept": MEDIA_TYPE}
        cached = self._cache.get(key)
        if cached is not None:
            headers["If-None-Match"] = cached[0]
        r = self._get(f"/collections/{collection}/map", params, headers)
        if r.status_code == 304 and cached is not None:
            self.stats["not_modified"] += 1
            self._cache.move_to_end(key)
            return cached[1]
        if r.status_code == 204:
            return None
        ctype = r.headers.get("content-type", "")
        if not ctype.startswith(MEDIA_TYPE):
            raise ClientError(r.status_code, "UnexpectedMediaType",
                              f"expected {MEDIA_TYPE}, got {ctype!r}", str(r.url))
        data = r.content
        etag = r.headers.get("etag")
        if etag and self.cache_size > 0:
            self._cache[key] = (etag, data)
            self._cache.move_to_end(key)
            while len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        return data

    def map(self, collection: str, bbox: Sequence[float] | None = None,
            profile: str = "compact") -> DecodedMap | None:
        """A collection's map clipped to ``bbox``, decoded.

        Parameters
        ----------
        collection : str
        bbox : (xmin, ymin, xmax, ymax), optional
            In CRS84; the box's frame becomes map edges.  None: the whole map.
        profile : {"compact", "paper"}

        Returns
        -------
        DecodedMap or None
            None when no feature lies in ``bbox``.  ``.to_geodataframe()``
            gives the features (in the source CRS), ``.triangles`` the
            triangulation.
        """
        data = self.map_bytes(collection, bbox, profile)
        return None if data is None else decode(data)

    def progressive_map(self, collection: str, bbox: Sequence[float] | None = None,
                        level: int = 0):
        """Levels 0 to `level` of a collection's map (docs/levels.md), to refine later.

        Returns
        -------
        ProgressiveMap or None
            ``.decoded()`` is the level's `DecodedMap`; `refine` fetches only the
            refinements beyond it.  None when no feature lies in ``bbox``.
        """
        from .codec.progressive import open_progressive

        data = self.map_bytes(collection, bbox, level=level)
        return None if data is None else open_progressive(data)

    def refine(self, pmap, collection: str, bbox: Sequence[float] | None = None,
               level: int | None = None) -> None:
        """Bring a `progressive_map` to `level` (default: the exact one) by fetching only the
        refinements from the level it holds (``from=K``), applied in place."""
        top = len(pmap.tolerances) - 1 if level is None else level
        if top <= pmap.level:
            return
        data = self.map_bytes(collection, bbox, level=top, start=pmap.level)
        if data is None:
            raise ClientError(204, "NoContent", "the map is gone from this bbox", collection)
        pmap.refine(data)

    # -- tiled maps (server/tiles.py)
    def tileset(self, collection: str, bbox: Sequence[float] | None = None) -> dict:
        """A tiled collection: its tiling, grid and the tiles held (those `bbox` touches,
        in the map's own CRS)."""
        return self._json(f"/collections/{collection}/tiles", _bbox_param(bbox))

    def tile(self, collection: str, z: int, x: int, y: int) -> DecodedMap:
        """One tile, decoded (its ``tile`` attribute says where it lies)."""
        r = self._get(f"/collections/{collection}/tiles/{z}/{x}/{y}", None,
                      {"Accept": MEDIA_TYPE})
        return decode(r.content)

    def tiled_map(self, collection: str, bbox: Sequence[float] | None = None):
        """The features of a tiled collection whose tiles `bbox` touches, stitched from the
        tiles: a GeoDataFrame (id, properties, geometry in the map's CRS).

        A feature cut by a tile line is whole and exact when all of its tiles are fetched;
        one reaching beyond the tiles of `bbox` brings in the neighbouring tiles it needs.
        """
        import numpy as np
        import shapely

        from .tiles.stitch import stitch_around

        gpd = need("geopandas", "geo", "Client.tiled_features")

        held = [(t["z"], t["x"], t["y"]) for t in self.tileset(collection)["tiles"]]
        first = [(t["z"], t["x"], t["y"]) for t in self.tileset(collection, bbox)["tiles"]]
        st, wanted = stitch_around(lambda z, x, y: self.tile(collection, z, x, y), first, held)
        feats = st.features(only=wanted)
        geoms = np.empty(len(feats), dtype=object)
        geoms[:] = list(feats.values())
        if st.grid is not None and len(geoms):
            geoms = shapely.transform(geoms, st.grid.to_crs_coords)
        return gpd.GeoDataFrame([{"id": i, **st.properties[i]} for i in feats], geometry=geoms,
                                crs=None if st.grid is None else st.grid.crs)
