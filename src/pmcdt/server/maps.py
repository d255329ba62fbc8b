"""The pmcdt representation: a collection's map clipped to a bbox, encoded and cached.

A request's bbox (CRS84) becomes a *region* on the collection's integer grid:
for a lon/lat source the box rounded outwards to whole cells, for a projected
source the box's densified outline reprojected and rounded; either way clamped
to the data's extent.  The region is the cache key (with the profile), so
requests that differ by less than a cell share one encoding, and the ETag is
a hash of the key and of the source file's fingerprint: a client's
``If-None-Match`` is answered 304 without encoding anything, even after the
entry left the cache.

Building a clipped map: the features the region touches (STRtree) are
intersected with it (shapely), so the region's outline becomes map edges, and
the pieces go through the regular pipeline on the collection's own grid
(:func:`pmcdt.planarmap.build` with the grid handed over as a TopoJSON-style
transform, then :class:`pmcdt.pipeline.Pipeline`: the conforming triangulation,
embedding and the codec).
"""

from __future__ import annotations

import asyncio
import hashlib
import logging
import math
import os
import time
import warnings
from collections import OrderedDict
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np
import shapely
from starlette.concurrency import run_in_threadpool

from .. import __version__
from .collections import Collection
from .errors import ApiError

log = logging.getLogger("pmcdt.server")

#: Vertices per side of the bbox outline reprojected into a projected source CRS.
DENSIFY = 32


@dataclass(frozen=True)
class MapKey:
    """What identifies an encoding: collection, region on its grid, profile.

    ``region`` is None for the whole map, else a tuple of integer grid
    coordinates (x0, y0, x1, y1 for a box; a flat ring for a polygon).
    """

    collection: str
    region: tuple[int, ...] | None
    profile: str
    progressive: bool = False  # a progressive stream of the map's levels (docs/levels.md)


@dataclass
class MapResult:
    """An encoded map (``data`` is None when no feature lies in the region)."""

    data: bytes | None
    etag: str
    features: int
    dropped: int
    seconds: float


def region_of(c: Collection, bbox: tuple[float, float, float, float] | None
              ) -> tuple[int, ...] | None:
    """The grid region of a CRS84 bbox, or None when it covers the whole map.

    Raises
    ------
    ApiError
        400 when the bbox cannot be expressed in the source CRS.
    """
    if bbox is None:
        return None
    o = np.asarray(c.grid_origin)
    s = np.asarray(c.grid_scale)
    ex = c.extent_grid
    lo_x, lo_y = math.floor(ex[0]), math.floor(ex[1])
    hi_x, hi_y = math.ceil(ex[2]), math.ceil(ex[3])
    if not c.crs84 or c.crs is None or c.lonlat:
        # The box itself, rounded outwards so the map covers all of it.
        # Clipped to just around the data first: a huge box (1e308) is the whole map.
        with np.errstate(over="ignore", invalid="ignore"):
            g0 = np.clip((np.asarray(bbox[:2]) - o) / s, [lo_x - 1, lo_y - 1], [hi_x + 1, hi_y + 1])
            g1 = np.clip((np.asarray(bbox[2:]) - o) / s, [lo_x - 1, lo_y - 1], [hi_x + 1, hi_y + 1])
        x0, y0 = max(math.floor(g0[0]), lo_x), max(math.floor(g0[1]), lo_y)
        x1, y1 = min(math.ceil(g1[0]), hi_x), min(math.ceil(g1[1]), hi_y)
        if x0 <= lo_x and y0 <= lo_y and x1 >= hi_x and y1 >= hi_y:
            return None
        if x0 >= x1 or y0 >= y1:
            return (x0, y0, x0, y0)  # empty: no area in common with the data
        return (x0, y0, x1, y1)
    import pyproj

    t = np.linspace(0.0, 1.0, DENSIFY, endpoint=False)
    x0, y0, x1, y1 = bbox
    ring = np.concatenate([
        np.column_stack([x0 + (x1 - x0) * t, np.full_like(t, y0)]),
        np.column_stack([np.full_like(t, x1), y0 + (y1 - y0) * t]),
        np.column_stack([x1 - (x1 - x0) * t, np.full_like(t, y1)]),
        np.column_stack([np.full_like(t, x0), y1 - (y1 - y0) * t])])
    if c.from84 is None:
        c.from84 = pyproj.Transformer.from_crs("OGC:CRS84", c.crs, always_xy=True)
    tr = c.from84
    px, py = tr.transform(ring[:, 0], ring[:, 1])
    xy = np.column_stack([px, py])
    if not np.isfinite(xy).all():
        raise ApiError(400, f"bbox {list(bbox)} lies outside the area of collection "
                            f"{c.id!r}'s CRS")
    gi = np.rint((xy - o) / s).astype(np.int64)
    poly = shapely.Polygon(gi)
    ext = shapely.box(lo_x, lo_y, hi_x, hi_y)
    if poly.is_valid and poly.contains(ext):
        return None
    return tuple(int(v) for v in gi.reshape(-1))


#: Zoom z draws the map (or the requested area) this many times 2**z pixels wide.
ZOOM_PIXELS = 256
#: A level serves a zoom when its tolerance is at most this many of its pixels (as the viewer's
#: web/src/refine.js decides).
LEVEL_PIXELS = 1.5


def level_for_zoom(tolerances: list[float], c: Collection, region: tuple[int, ...] | None,
                   zoom: int) -> int:
    """The coarsest level that serves ``zoom=`` (docs/levels.md): its tolerance, in grid
    cells, at most `LEVEL_PIXELS` pixels of the area drawn ``ZOOM_PIXELS * 2**zoom`` wide."""
    if region is None:
        x0, y0, x1, y1 = c.extent_grid
    else:
        xs, ys = region[0::2], region[1::2]
        x0, y0, x1, y1 = min(xs), min(ys), max(xs), max(ys)
    pixel = max(x1 - x0, y1 - y0, 1.0) / (ZOOM_PIXELS * 2.0 ** zoom)
    return next((k for k, t in enumerate(tolerances) if t <= LEVEL_PIXELS * pixel),
                len(tolerances) - 1)


def region_geometry(region: tuple[int, ...]) -> shapely.Geometry:
    """The shapely polygon of a region tuple (grid units)."""
    if len(region) == 4:
        return shapely.box(*region)
    poly = shapely.Polygon(np.asarray(region, dtype=np.float64).reshape(-1, 2))
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    return poly


def etag_of(c: Collection, key: MapKey) -> str:
    """Strong ETag of an encoding: the key, the source's fingerprint, the pmcdt version."""
    text = f"{c.fingerprint}|{key.region}|{key.profile}|{__version__}" + (
        "|levels" if key.progressive else "")
    return '"' + hashlib.sha1(text.encode()).hexdigest()[:24] + '"'


def _polygonal(g):
    """The polygonal part of an intersection result (lines and points where it only touches)."""
    if g is None or g.is_empty:
        return None
    if g.geom_type in ("Polygon", "MultiPolygon"):
        return g if g.area > 0 else None
    parts = [p for p in shapely.get_parts(g) if p.geom_type in ("Polygon", "MultiPolygon")
             and p.area > 0]
    if not parts:
        return None
    return shapely.union_all(parts) if len(parts) > 1 else parts[0]


def _valid_geoms(c: Collection) -> np.ndarray:
    """The grid geometries with invalid ones repaired (once per collection), for overlay.

    GEOS overlay refuses invalid polygons (self-touching rings are common in
    real data); the repair is the one :func:`pmcdt.read` applies after
    rounding (``make_valid``, method "structure"), keeping the polygonal part.
    """
    v = c.valid_grid
    if v is None:
        v = c.geoms_grid.copy()
        bad = np.flatnonzero(~shapely.is_valid(v) & ~shapely.is_missing(v))
        for k in bad:
            fixed = shapely.make_valid(v[k], method="structure", keep_collapsed=False)
            v[k] = _polygonal(fixed)
        c.valid_grid = v
    return v


def clip(c: Collection, region: tuple[int, ...] | None) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the features in a region and their geometries clipped to it (grid units)."""
    if region is None:
        rows = np.flatnonzero(~shapely.is_missing(c.geoms_grid))
        return rows, c.geoms_grid[rows]
    reg = region_geometry(region)
    rows = np.sort(c.tree_grid.query(reg, predicate="intersects"))
    cut = shapely.intersection(_valid_geoms(c)[rows], reg)
    keep, out = [], []
    for k, g in enumerate(cut):
        p = _polygonal(g)
        if p is not None:
            keep.append(k)
            out.append(p)
    geoms = np.empty(len(out), dtype=object)
    geoms[:] = out
    return rows[np.asarray(keep, dtype=np.int64)], geoms


def build_map(c: Collection, key: MapKey, verify: bool = True) -> MapResult:
    """Clip, build the planar map, conform, embed and encode (CPU work; run it in a thread)."""
    from ..io import Layer, TopoGrid
    from ..pipeline import Pipeline
    from ..planarmap import build

    t0 = time.perf_counter()
    rows, geoms = clip(c, key.region)
    etag = etag_of(c, key)
    if not len(rows):
        return MapResult(None, etag, 0, 0, time.perf_counter() - t0)
    ids = np.empty(len(rows), dtype=object)
    ids[:] = list(c.ids[rows])
    # The collection's grid handed over as a TopoJSON transform: the geometries
    # are already in its units, so the clipped map is on the whole map's grid.
    lay = Layer(geometries=geoms, columns={k: v[rows] for k, v in c.columns.items()},
                crs=c.crs, source=f"collection {c.id!r}", layer=None,
                topo_grid=TopoGrid(translate=c.grid_origin, scale=c.grid_scale), topo_ids=ids)
    with warnings.catch_warnings():
        # Features too small for the grid are dropped (and counted), not fatal.
        warnings.simplefilter("ignore")
        try:
            pm = build(lay, on_error="warn", progress=False)
        except ValueError as e:
            raise ApiError(422, f"cannot build the map of {c.id!r} in this bbox: {e}",
                           "MapNotBuildable") from None
    if key.progressive:
        from ..levels.stream import encode_progressive

        data = encode_progressive(pm, verify=verify, progress=False)
    else:
        data = Pipeline(profile=key.profile, verify=verify).encode(pm).data
    dt = time.perf_counter() - t0
    log.info("encoded %s region %s (%s): %d features, %d bytes in %.3f s", c.id,
             "whole" if key.region is None else key.region[:4], key.profile,
             len(pm.features.ids), len(data), dt)
    return MapResult(data, etag, len(pm.features.ids), len(pm.report.dropped), dt)


class MapCache:
    """LRU cache of encodings with single-flight builds.

    Used from the event loop only; the builds themselves run in Starlette's
    thread pool, and concurrent requests for the same key wait on one build.

    Parameters
    ----------
    collections : dict of str to Collection
    max_bytes : int
        Total size of the cached streams before the least recently used go.
    max_builds : int, optional
        Builds running at once (default: the number of CPUs).
    verify : bool
        Have the encoder decode its own output again (the codec's self-check).
    """

    def __init__(self, collections: dict[str, Collection], max_bytes: int = 256 << 20,
                 verify: bool = True, max_builds: int | None = None,
                 max_queue: int | None = None, executor: Executor | None = None):
        self.collections = collections
        # Builds waiting for a slot beyond this answer 503 at once (with Retry-After).
        self.max_queue = max_queue if max_queue is not None else 4 * (max_builds or
                                                                      os.cpu_count() or 1)
        self.queued = 0
        # A process pool (`start_workers`): encodes then never hold the event loop's GIL.
        self.executor = executor
        # Builds are CPU-bound: more at once than cores only adds memory and
        # latency, while cache hits and items must stay quick meanwhile.
        self.max_builds = max_builds or max(1, os.cpu_count() or 1)
        self._slots: asyncio.Semaphore | None = None
        self.max_bytes = max_bytes
        self.verify = verify
        self._lru: OrderedDict[MapKey, MapResult] = OrderedDict()
        self._bytes = 0
        self._pending: dict[MapKey, asyncio.Future] = {}
        self.hits = 0
        self.builds = 0

    async def _build(self, key: MapKey) -> MapResult:
        if self.executor is None:
            return await run_in_threadpool(build_map, self.collections[key.collection], key,
                                           self.verify)
        return await asyncio.get_running_loop().run_in_executor(
            self.executor, _build_in_worker, key, self.verify)

    def peek(self, key: MapKey) -> MapResult | None:
        r = self._lru.get(key)
        if r is not None:
            self._lru.move_to_end(key)
        return r

    def _put(self, key: MapKey, r: MapResult) -> None:
        self._lru[key] = r
        self._bytes += len(r.data or b"")
        while self._bytes > self.max_bytes and len(self._lru) > 1:
            _k, old = self._lru.popitem(last=False)
            self._bytes -= len(old.data or b"")

    async def get(self, key: MapKey) -> MapResult:
        """The encoding of ``key``: from the cache, a build in progress, or a new build."""
        r = self.peek(key)
        if r is not None:
            self.hits += 1
            return r
        fut = self._pending.get(key)
        if fut is not None:
            self.hits += 1
            return await asyncio.shield(fut)
        fut = asyncio.get_running_loop().create_future()
        self._pending[key] = fut
        try:
            if self._slots is None:
                self._slots = asyncio.Semaphore(self.max_builds)
            if self._slots.locked() and self.queued >= self.max_queue:
                raise ApiError(503, f"{self.queued} map encodings are waiting already; retry "
                                    f"in {RETRY_AFTER} s",
                               headers={"Retry-After": str(RETRY_AFTER)})
            self.queued += 1
            try:
                await self._slots.acquire()
            finally:
                self.queued -= 1
            try:
                self.builds += 1
                r = await self._build(key)
            finally:
                self._slots.release()
        except BaseException as e:
            fut.set_exception(e)
            fut.exception()  # mark retrieved: waiters, if any, get it re-raised
            raise
        finally:
            self._pending.pop(key, None)
        self._put(key, r)
        fut.set_result(r)
        return r


#: Seconds a client told 503 (queue full) should wait before asking again.
RETRY_AFTER = 2

#: The collections, as the worker processes inherit them (`start_workers`).
_WORKER_COLLECTIONS: dict[str, Collection] = {}


def _build_in_worker(key: MapKey, verify: bool) -> MapResult:
    return build_map(_WORKER_COLLECTIONS[key.collection], key, verify)


def _ready() -> int:
    return os.getpid()


def _worker_init() -> None:
    """Ctrl-C stops the server, which then stops its workers: they ignore it themselves, and
    die of SIGTERM (not of the server's handler, which the fork copied)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def start_workers(collections: dict[str, Collection], n: int) -> Executor:
    """A pool of `n` forked worker processes that build maps of `collections` (inherited, not
    pickled); every worker is started at once, before the server takes requests."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, wait

    _WORKER_COLLECTIONS.clear()
    _WORKER_COLLECTIONS.update(collections)
    pool = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork"),
                               initializer=_worker_init)
    wait([pool.submit(_ready) for _ in range(n)])
    return pool


def stop_workers(pool: Executor) -> None:
    """Stop the pool now: its workers are terminated, not waited for (an encode of a whole
    map would otherwise hold the server's exit for as long as it takes)."""
    procs = list(getattr(pool, "_processes", {}).values())  # the stdlib keeps no public list
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.terminate()
