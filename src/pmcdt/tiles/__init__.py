"""Tiled maps: a quadtree of tiles on the map's grid, built and encoded on Dask workers.

`tiles` runs the stages (docs/tiles.md): read the source by batches and choose the grid
(`partition.scan`, `partition.plan`); send every feature to each tile its box touches
(`partition.partition`, one fragment file per batch and tile); per tile, build the planar map
of its features on the whole map's grid, cut it to the tile's box with exact seams
(`cut.cut_to_box`) and encode it (`build.build_tile`); check that neighbours agree on every
shared line; write ``OUT/{z}/{x}/{y}.pmcdt`` or one archive (`pmcdt.codec.archive`).
`stitch.stitch` puts decoded tiles back together into the whole map's features, exactly.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..extras import need
from .build import build_tile
from .cut import CutError, TileCut, cut_to_box
from .partition import BATCH_SIZE, batches, finish_grid, partition, plan, reach, scan
from .scheme import Tiling
from .stitch import Stitcher, StitchError, stitch

#: Name of the metadata file of a tile folder.
METADATA = "tiles.json"


class SeamError(ValueError):
    """Two neighbouring tiles disagree on their shared line."""


@dataclass
class TiledMap:
    """What `tiles` wrote.

    Attributes
    ----------
    path : Path
        The folder, or the archive file.
    tiling : Tiling
    grid : Grid
    tiles : list of dict
        Per tile with features: ``z, x, y, bytes, features``, and ``rows``, the features
        its build took (those near it).
    features : int
        Features of the map that went into tiles.
    dropped : list
        Ids of the features dropped (``on_error="warn"``).
    """

    path: Path
    tiling: Tiling
    grid: Any
    tiles: list[dict] = field(default_factory=list)
    features: int = 0
    dropped: list = field(default_factory=list)

    @property
    def bytes(self) -> int:
        """Bytes of every tile's stream together."""
        return sum(t["bytes"] for t in self.tiles)


class _Runner:
    """Runs one stage's tasks: on a Dask cluster, or here (``scheduler="inline"``)."""

    def __init__(self, scheduler: Any, progress: bool):
        self.progress = progress
        self.client = self.cluster = None
        if scheduler == "inline":
            return
        need("distributed", "dask", "pmcdt tiles on Dask (scheduler='inline' needs none)")
        from distributed import Client, LocalCluster

        if scheduler is None:
            self.cluster = LocalCluster(n_workers=2, threads_per_worker=1,
                                        dashboard_address=":0", processes=True)
            self.client = Client(self.cluster)
        elif isinstance(scheduler, str):
            self.client = Client(scheduler)
        else:
            self.client = scheduler  # a distributed.Client

    def share(self, value: Any) -> Any:
        return value if self.client is None else self.client.scatter(value, broadcast=True)

    def map(self, desc: str, fn, items: list[tuple], *shared: Any) -> list:
        bar = None
        if self.progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=len(items), desc=desc, unit="task", leave=False)
        try:
            if self.client is None:
                out = []
                for it in items:
                    out.append(fn(*it, *shared))
                    if bar is not None:
                        bar.update()
                return out
            from distributed import as_completed

            futures = [self.client.submit(fn, *it, *shared, pure=False) for it in items]
            for _f in as_completed(futures):
                if bar is not None:
                    bar.update()
            return self.client.gather(futures)
        finally:
            if bar is not None:
                bar.close()

    def close(self) -> None:
        if self.cluster is not None:
            self.client.close()
            self.cluster.close()


def _extent(scans: list[dict], p) -> tuple[tuple[int, int], tuple[int, int]]:
    from .partition import grid_geometries

    w = np.concatenate([s["witnesses"] for s in scans])
    import shapely

    from ..io import Layer

    pts = shapely.points(w)
    g = grid_geometries(Layer(geometries=pts, columns={}, crs=None, source="",
                              topo_grid=scans[0]["topo_grid"]), p)
    c = np.rint(shapely.get_coordinates(g)).astype(np.int64)
    lo, hi = c.min(axis=0), c.max(axis=0)
    return (int(lo[0]), int(lo[1])), (int(hi[0]), int(hi[1]))


def tiles(source: Any, out: str | Path, zoom: int | None = None, tile_size: int | None = None,
          scheduler: Any = None, archive: bool = False, layer: str | None = None,
          id_field: str | None = None, precision: float | None = None, bits: int | None = None,
          crs: str | None = None, overlap_rule: str = "first", on_error: str = "raise",
          profile: str = "compact", budget: Any = "auto", progress: bool | None = None,
          batch_size: int = BATCH_SIZE) -> TiledMap:
    """Cut a map into a quadtree of tiles, each built and encoded on a Dask worker.

    Parameters
    ----------
    source : str, Path or GeoDataFrame
        As `pmcdt.read` (GDAL files are read by batches of `batch_size` rows on the workers).
    out : str or Path
        The folder to write ``{z}/{x}/{y}.pmcdt`` and ``tiles.json`` into, or with `archive`
        the archive file (docs/format.md, "Tile archive").
    zoom : int, optional
        Cut the map's grid extent into ``2^zoom x 2^zoom`` tiles.
    tile_size : int, optional
        Instead of `zoom`: tiles of this many grid cells a side (at least 2).
    scheduler : str, distributed.Client or None
        A running Dask scheduler's address or client; None starts a 2-worker LocalCluster;
        ``"inline"`` runs every task in this process.
    archive : bool
        Write one archive file instead of a folder.
    layer, id_field, precision, bits, crs, overlap_rule, on_error
        As `pmcdt.read` (snapping is not available for tiles: it depends on features
        beyond a tile).
    profile, budget
        As `pmcdt.encode`.
    progress : bool, optional
        Progress bars (default: when stderr is a terminal).

    Returns
    -------
    TiledMap

    Raises
    ------
    ValueError
        Bad options or input (as `pmcdt.read`); `CutError` when a tile line cannot be cut
        without changing the map's topology; `SeamError` when neighbouring tiles disagree.
    """
    import sys

    if (zoom is None) == (tile_size is None):
        raise ValueError("give one of zoom and tile_size")
    if profile not in ("compact", "paper"):
        raise ValueError(f"profile must be 'compact' or 'paper', got {profile!r}")
    progress = sys.stderr.isatty() if progress is None else progress
    out = Path(out)
    _clear(out, archive)
    refs = batches(source, layer, batch_size)
    runner = _Runner(scheduler, progress)
    scratch = tempfile.mkdtemp(prefix=".pmcdt-tiles-", dir=str(out.parent if archive else
                                                                out.parent))
    try:
        scans = runner.map("scan", scan, [(b,) for b in refs], id_field)
        p = plan(scans, id_field, precision, bits, crs)
        lo, hi = _extent(scans, p)
        tiling = Tiling.of_extent(lo, hi, zoom=zoom, tile_size=tile_size)
        shared = runner.share(p)
        parts = runner.map("partition", partition, [(b, shared, tiling, scratch, i)
                                                    for i, b in enumerate(refs)])
        p = replace(p, grid=finish_grid(p.grid, parts))
        shared = runner.share(p)
        reaches = reach(parts)
        todo = sorted(reaches)
        folder = None if archive else str(out)
        if folder is not None:
            out.mkdir(parents=True, exist_ok=True)
        options = {"overlap_rule": overlap_rule, "on_error": on_error, "profile": profile,
                   "budget": budget}
        results = runner.map("tiles", build_tile, [(scratch, x, y, reaches[x, y])
                                                   for x, y in todo], shared, tiling, options,
                             folder)
        if {r.get("noding") for r in results} >= {"exact", "snap rounding"}:
            # The whole map's noding needed snap rounding (somewhere): so must every tile's.
            redo = [i for i, r in enumerate(results) if r.get("noding") == "exact"]
            again = runner.map("tiles (snap rounding)", build_tile,
                               [(scratch, *todo[i], reaches[todo[i]]) for i in redo], shared,
                               tiling, {**options, "noding": "snap rounding"}, folder)
            for i, r in zip(redo, again):
                results[i] = r
    finally:
        runner.close()
        shutil.rmtree(scratch, ignore_errors=True)
    check_seams(results)
    done = [r for r in results if r["bytes"]]
    meta = {"z": tiling.zoom, "tiles": [[r["z"], r["x"], r["y"]] for r in done]}
    tm = TiledMap(out, tiling, p.grid, [{k: r[k] for k in ("z", "x", "y", "bytes", "features",
                                                           "rows")} for r in done],
                  features=len(p.ids), dropped=sorted({d for r in results for d in r["dropped"]},
                                                      key=repr))
    tm.features -= len(tm.dropped)
    if archive:
        from ..codec.archive import write_archive

        write_archive(out, {(r["z"], r["x"], r["y"]): r["data"] for r in done},
                      metadata(tiling, p.grid))
    else:
        (out / METADATA).write_text(json.dumps({**metadata(tiling, p.grid), **meta}, indent=1))
    return tm


def _clear(out: Path, archive: bool) -> None:
    """Make room for the output: a tile folder written before is replaced, anything else that
    is in the way is an error (nothing is overwritten silently)."""
    if archive:
        if out.is_dir():
            raise ValueError(f"{out} is a folder; --archive writes a file")
        return
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"{out} is a file; without --archive the tiles go into a folder")
    if (out / METADATA).is_file():
        old = json.loads((out / METADATA).read_text())
        shutil.rmtree(out / str(int(old.get("z", -1))), ignore_errors=True)
        (out / METADATA).unlink()
    if any(out.iterdir()):
        raise ValueError(f"{out} is not empty and holds no tiles written before: choose "
                         "another output folder")


def metadata(tiling: Tiling, grid) -> dict:
    """What a reader of the tiles needs besides the streams: the tiling and the grid."""
    return {"format": "pmcdt-tiles", "version": 1, "tiling": tiling.to_json(),
            "grid": {"origin": list(grid.origin), "scale": list(grid.scale), "crs": grid.crs}}


def check_seams(results: list[dict]) -> None:
    """Neighbours must agree on what lies on their shared line (else `SeamError`)."""
    by = {(r["x"], r["y"]): r for r in results if r["sides"]}
    for (x, y), r in by.items():
        for side, other, oside in (("E", (x + 1, y), "W"), ("N", (x, y + 1), "S")):
            o = by.get(other)
            if o is not None and r["sides"][side] != o["sides"][oside]:
                raise SeamError(f"tiles {r['z']}/{x}/{y} and {r['z']}/{other[0]}/{other[1]} "
                                "disagree on their shared line: their features' planar maps "
                                "differ there (noding that depends on features beyond both "
                                "tiles); try another tile size")


__all__ = ["CutError", "SeamError", "StitchError", "Stitcher", "TileCut", "TiledMap", "Tiling",
           "check_seams", "cut_to_box", "stitch", "tiles"]
