"""Reading a map by batches and sending each feature to every tile its box touches.

No step needs the whole map in one process: the grid comes from a few witness coordinates
of each batch (`quantize.lossless_witnesses`), the ids from the id column alone, and each
batch writes its features into one fragment file per tile it touches.
"""

from __future__ import annotations

import os
import pickle
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..io import Layer, read_layer, select_ids
from ..io.layer import ID_CANDIDATES, TopoGrid
from ..planarmap.model import Grid
from ..planarmap.quantize import ON_GRID_TOL, choose_grid, lossless_witnesses, to_grid
from .scheme import Tiling

#: Features per batch read from a GDAL source.
BATCH_SIZE = 50_000


@dataclass(frozen=True)
class Batch:
    """Rows ``start`` to ``start + count`` of a source: a GDAL path, or a layer in memory."""

    start: int
    count: int
    path: str | None = None
    layer_name: str | None = None
    layer: Layer | None = None

    row_group: int | None = None  # a GeoParquet row group

    def read(self) -> Layer:
        if self.layer is not None:
            return self.layer
        if self.row_group is not None:
            from ..io.parquet import read_parquet

            return read_parquet(Path(self.path), row_group=self.row_group)
        from ..io.gdal import read_gdal

        return read_gdal(Path(self.path), self.layer_name, skip=self.start, count=self.count)


def _slice(lay: Layer, start: int, stop: int) -> Layer:
    return Layer(geometries=lay.geometries[start:stop],
                 columns={k: v[start:stop] for k, v in lay.columns.items()}, crs=lay.crs,
                 source=lay.source, layer=lay.layer, topo_grid=lay.topo_grid,
                 topo_ids=None if lay.topo_ids is None else lay.topo_ids[start:stop],
                 notes=list(lay.notes))


def batches(source: Any, layer: str | None = None, batch_size: int = BATCH_SIZE
            ) -> list[Batch]:
    """The batches of a source: the row groups of a GeoParquet file or row ranges of a GDAL
    file (each read where it is processed), or slices of a TopoJSON topology or GeoDataFrame,
    which are read whole."""
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.exists():
            raise ValueError(f"{path}: no such file")
        from ..io.parquet import is_parquet
        from ..io.topojson import is_topojson

        if path.is_file() and is_parquet(path):
            import pyarrow.parquet as pq

            md = pq.ParquetFile(path).metadata
            starts = np.cumsum([0] + [md.row_group(i).num_rows for i in range(md.num_row_groups)])
            return [Batch(int(starts[i]), int(starts[i + 1] - starts[i]), str(path),
                          row_group=i) for i in range(md.num_row_groups)]
        if not (path.is_file() and is_topojson(path)):
            from ..io.gdal import import_pyogrio, read_gdal

            read_gdal(path, layer, count=1)  # the layer exists and is the only one, or an error
            pyogrio = import_pyogrio()
            try:
                info = pyogrio.read_info(path, layer=layer)
            except Exception as e:  # noqa: BLE001 - GDAL's errors name the file
                raise ValueError(f"{path}: {e}") from None
            n = int(info["features"])
            if n < 0:
                n = len(pyogrio.read_dataframe(path, layer=layer, read_geometry=False,
                                               columns=[]))
            name = layer if layer is not None else str(pyogrio.list_layers(path)[0, 0])
            return [Batch(s, min(batch_size, n - s), str(path), name)
                    for s in range(0, n, batch_size)] or [Batch(0, 0, str(path), name)]
    lay = read_layer(source, layer)
    n = len(lay)
    return [Batch(s, min(batch_size, n - s), layer=_slice(lay, s, s + batch_size))
            for s in range(0, n, batch_size)] or [Batch(0, 0, layer=lay)]


def _coords(lay: Layer) -> np.ndarray:
    geoms = np.asarray(lay.geometries, dtype=object)
    ok = np.array([g is not None for g in geoms], dtype=bool)
    return shapely.get_coordinates(geoms[ok]) if ok.any() else np.empty((0, 2))


def scan(batch: Batch, id_field: str | None) -> dict:
    """What the grid and the ids need from one batch (run on a worker)."""
    lay = batch.read()
    xy = _coords(lay)
    names = [id_field] if id_field is not None else [c for c in ID_CANDIDATES
                                                      if c in lay.columns]
    return {"n": len(lay), "witnesses": lossless_witnesses(xy), "crs": lay.crs,
            "topo_grid": lay.topo_grid, "columns": {c: lay.columns[c] for c in names
                                                     if c in lay.columns},
            "topo_ids": lay.topo_ids, "source": lay.source, "layer": lay.layer,
            "notes": lay.notes}


@dataclass
class Plan:
    """What every tile needs to build its map the way the whole map would be built."""

    grid: Grid
    topo: TopoGrid | None      # the grid the batches' coordinates are in, if already integer
    ids: np.ndarray            # the id of every input row
    id_field: str | None
    id_source: str
    source: str
    layer: str | None
    crs: str | None


def plan(scans: list[dict], id_field: str | None, precision: float | None, bits: int | None,
         crs: str | None) -> Plan:
    """The grid and the ids of the whole map from its batches' scans."""
    first = scans[0]
    topo = first["topo_grid"]
    witnesses = np.concatenate([s["witnesses"] for s in scans])
    if topo is not None and (precision is not None or bits is not None):
        t, sc = np.asarray(topo.translate), np.asarray(topo.scale)
        witnesses, topo = witnesses * sc + t, None  # re-quantizing a topology: CRS first
    grid = choose_grid(witnesses, topo, precision, bits)
    grid = replace(grid, crs=crs if crs is not None else first["crs"])
    n = sum(s["n"] for s in scans)
    cols = {c: np.concatenate([s["columns"][c] for s in scans])
            for c in first["columns"] if all(c in s["columns"] for s in scans)}
    topo_ids = (np.concatenate([s["topo_ids"] for s in scans])
                if all(s["topo_ids"] is not None for s in scans) else None)
    lay = Layer(geometries=np.empty(n, dtype=object), columns=cols, crs=grid.crs,
                source=first["source"], layer=first["layer"], topo_ids=topo_ids)
    ids, id_source = select_ids(lay, id_field)
    return Plan(grid, first["topo_grid"] if topo is not None else None, ids, id_field,
                id_source, first["source"], first["layer"], grid.crs)


def grid_geometries(lay: Layer, p: Plan) -> np.ndarray:
    """A batch's geometries in grid units (floats, not yet rounded), as the whole build has."""
    geoms = np.asarray(lay.geometries, dtype=object)
    if lay.topo_grid is not None and p.topo is None:
        t, s = np.asarray(lay.topo_grid.translate), np.asarray(lay.topo_grid.scale)
        geoms = shapely.transform(geoms, lambda c: c * s + t)
    out = np.empty(len(geoms), dtype=object)
    ok = np.array([g is not None for g in geoms], dtype=bool)
    if ok.any():
        out[ok] = to_grid(geoms[ok], p.grid, p.topo is not None)
        if p.topo is not None:  # a topology moved by whole cells into the grid's range
            shift = np.rint((np.asarray(p.grid.origin) - np.asarray(p.topo.translate))
                            / np.asarray(p.topo.scale))
            if shift.any():
                out[ok] = shapely.transform(out[ok], lambda c: c - shift)
    return out


def partition(batch: Batch, p: Plan, tiling: Tiling, scratch: str, index: int) -> dict:
    """Write one batch's features into a fragment per tile their boxes touch (on a worker).

    Returns the tiles written and the batch's largest quantization error (CRS units).
    """
    lay = batch.read()
    g = grid_geometries(lay, p)
    ok = np.flatnonzero(np.array([x is not None and not x.is_empty for x in g], dtype=bool))
    rows = batch.start + np.arange(len(lay))
    written: dict[tuple[int, int], int] = {}
    reach: dict[tuple[int, int], list[float]] = {}
    err, big = 0.0, 0.0
    if len(ok):
        b = shapely.bounds(g[ok])
        xy = _coords(lay)
        if len(xy) and p.topo is None:
            back = p.grid.to_crs_coords(p.grid.from_crs_coords(xy))
            err, big = float(np.max(np.abs(back - xy))), float(np.max(np.abs(xy)))
        k, tx, ty = tiling.touching(b)
        order = np.lexsort((k, ty, tx))
        k, tx, ty = k[order], tx[order], ty[order]
        cut = np.flatnonzero((np.diff(tx) != 0) | (np.diff(ty) != 0)) + 1
        reach = segment_reach(g[ok], tiling)
        for sel in np.split(np.arange(len(k)), cut):
            if not len(sel):
                continue
            x, y = int(tx[sel[0]]), int(ty[sel[0]])
            r = ok[k[sel]]
            frag = {"rows": rows[r], "ids": p.ids[rows[r]], "wkb": shapely.to_wkb(g[r]),
                    "bounds": b[k[sel]], "columns": {c: v[r] for c, v in lay.columns.items()}}
            d = Path(scratch) / f"{x}_{y}"
            d.mkdir(parents=True, exist_ok=True)
            with open(d / f"{index:06d}.pkl", "wb") as fh:
                pickle.dump(frag, fh, protocol=pickle.HIGHEST_PROTOCOL)
            written[(x, y)] = len(r)
            # A tile inside a feature, touched by none of its segments, still has a reach.
            reach.setdefault((x, y), [[float(v) for v in tiling.box(x, y)]])
    # Rows with no usable geometry go to tile (0, 0), where the build reports or drops them.
    bad = np.setdiff1d(np.arange(len(lay)), ok)
    if len(bad):
        d = Path(scratch) / "0_0"
        d.mkdir(parents=True, exist_ok=True)
        frag = {"rows": rows[bad], "ids": p.ids[rows[bad]], "wkb": None,
                "bounds": np.full((len(bad), 4), np.nan),
                "geometries": np.asarray(lay.geometries, dtype=object)[bad],
                "columns": {c: v[bad] for c, v in lay.columns.items()}}
        with open(d / f"{index:06d}-bad.pkl", "wb") as fh:
            pickle.dump(frag, fh, protocol=pickle.HIGHEST_PROTOCOL)
        written[(0, 0)] = written.get((0, 0), 0) + len(bad)
        reach.setdefault((0, 0), [[float(v) for v in tiling.box(0, 0)]])
    return {"tiles": written, "reach": reach, "error": err, "largest": big}


#: Boxes of long segments a tile's reach keeps apart before it merges them into one.
MAX_REACH_BOXES = 32


def segment_reach(geoms: np.ndarray, tiling: Tiling) -> dict[tuple[int, int], list[list[float]]]:
    """Per tile, the boxes of the ring segments that touch it (grown by a cell, as features
    are sent): the noding of what crosses a tile depends on the features near those
    segments, not on those near the rest of a large feature, which may span many tiles.
    The segments within a cell of the tile make one box; a longer one keeps its own (a
    frame around the map touches every tile with a few long sides)."""
    rings = shapely.get_rings(shapely.get_parts(geoms))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = np.flatnonzero(ring[1:] == ring[:-1])  # segment k joins xy[k] and xy[k + 1]
    a, c = xy[same], xy[same + 1]
    seg = np.column_stack([np.minimum(a, c), np.maximum(a, c)])
    k, tx, ty = tiling.touching(seg)
    out: dict[tuple[int, int], list[list[float]]] = {}
    if not len(k):
        return out
    order = np.lexsort((ty, tx))
    k, tx, ty = k[order], tx[order], ty[order]
    boxes = tiling.boxes(tx, ty).astype(np.float64)
    sb = seg[k]
    near = ((sb[:, :2] >= boxes[:, :2] - 1) & (sb[:, 2:] <= boxes[:, 2:] + 1)).all(axis=1)
    start = np.flatnonzero(np.r_[True, (np.diff(tx) != 0) | (np.diff(ty) != 0)])
    for lo, hi in zip(start.tolist(), np.r_[start[1:], len(k)].tolist()):
        tile = (int(tx[lo]), int(ty[lo]))
        b, m = sb[lo:hi], near[lo:hi]
        first = boxes[lo] if not m.any() else np.r_[b[m, :2].min(axis=0), b[m, 2:].max(axis=0)]
        out[tile] = merge_reach([first.tolist(), *np.unique(b[~m], axis=0).tolist()])
    return out


def merge_reach(boxes: list[list[float]]) -> list[list[float]]:
    """A reach as at most 1 + `MAX_REACH_BOXES` boxes: the first (the tile's surroundings)
    grown over boxes inside it, the others kept apart up to the limit, then all merged."""
    first, rest = boxes[0], []
    for b in boxes[1:]:
        if b[0] >= first[0] and b[1] >= first[1] and b[2] <= first[2] and b[3] <= first[3]:
            continue
        rest.append(b)
    if len(rest) > MAX_REACH_BOXES:
        allb = np.asarray([first, *rest])
        return [[*allb[:, :2].min(axis=0).tolist(), *allb[:, 2:].max(axis=0).tolist()]]
    return [first, *rest]


def finish_grid(grid: Grid, parts: list[dict]) -> Grid:
    """The grid with its lossless flag and error over every coordinate (as `choose_grid`)."""
    if grid.method == "topojson":
        return grid
    err = max((p["error"] for p in parts), default=0.0)
    big = max((p["largest"] for p in parts), default=0.0)
    lossless = err <= ON_GRID_TOL * grid.scale[0] + 8 * np.spacing(big)
    return replace(grid, lossless=bool(lossless), max_error=0.0 if lossless else err)


def reach(parts: list[dict]) -> dict[tuple[int, int], list[list[float]]]:
    """Per tile, the boxes of the ring segments that touch it (grid units, `segment_reach`)
    over every batch."""
    out: dict[tuple[int, int], list[list[float]]] = {}
    for part in parts:
        for t, boxes in part["reach"].items():
            if t not in out:
                out[t] = [list(b) for b in boxes]
                continue
            o, f = out[t][0], boxes[0]
            first = [min(o[0], f[0]), min(o[1], f[1]), max(o[2], f[2]), max(o[3], f[3])]
            out[t] = merge_reach([first, *out[t][1:], *boxes[1:]])
    return out


def read_fragments(scratch: str, tiles: list[tuple[int, int]],
                   within: list[list[float]] | None = None) -> dict | None:
    """The features of some tiles' fragments, each once, in input order; only those whose
    box touches one of the boxes `within` (grown by a cell) when given.  None when there is
    none."""
    frags = []
    for x, y in tiles:
        d = Path(scratch) / f"{x}_{y}"
        if not d.is_dir():
            continue
        for f in sorted(d.iterdir()):
            with open(f, "rb") as fh:
                frags.append(pickle.load(fh))
    if not frags:
        return None
    rows = np.concatenate([fr["rows"] for fr in frags])
    keep = np.ones(len(rows), dtype=bool)
    if within is not None:
        # The boxes written with the fragments: only the features kept are parsed.
        b = np.concatenate([fr["bounds"] for fr in frags])[:, None]
        w = np.asarray(within, dtype=np.float64).reshape(-1, 4)[None]
        keep = np.isnan(b[:, 0, 0]) | ((b[..., 0] <= w[..., 2] + 1) & (b[..., 2] >= w[..., 0] - 1)
                                       & (b[..., 1] <= w[..., 3] + 1)
                                       & (b[..., 3] >= w[..., 1] - 1)).any(axis=1)
    _, first = np.unique(rows, return_index=True)
    sel = first[keep[first]]
    order = sel[np.argsort(rows[sel], kind="stable")]
    none = [np.full(len(fr["rows"]), None, dtype=object) for fr in frags]
    wkb = np.concatenate([n if fr["wkb"] is None else fr["wkb"] for fr, n in zip(frags, none)])
    geoms = np.concatenate([fr["geometries"] if fr["wkb"] is None else n
                            for fr, n in zip(frags, none)])[order]
    parse = np.flatnonzero(wkb[order] != None)  # noqa: E711 - elementwise
    geoms[parse] = shapely.from_wkb(wkb[order][parse])
    names = list(frags[0]["columns"])
    return {"rows": rows[order],
            "ids": np.concatenate([fr["ids"] for fr in frags])[order],
            "geometries": geoms,
            "columns": {c: np.concatenate([fr["columns"][c] for fr in frags])[order]
                        for c in names}}


__all__ = ["BATCH_SIZE", "Batch", "Plan", "batches", "finish_grid", "grid_geometries",
           "partition", "plan", "reach", "read_fragments", "scan"]
