"""Reading tiles back: a tile folder (``{z}/{x}/{y}.pmcdt`` and ``tiles.json``) or an archive,
behind one interface."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..codec.archive import MAGIC, Archive
from .scheme import Tiling


class TileStore:
    """The tiles of a tiled map, from a folder or an archive file.

    Attributes
    ----------
    path : Path
    metadata : dict
        ``tiling``, ``grid`` (origin, scale, crs) as `pmcdt.tiles.tiles` wrote them.
    tiling : Tiling
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.archive = None
        if self.path.is_file():
            with open(self.path, "rb") as fh:
                if fh.read(len(MAGIC)) != MAGIC:
                    raise ValueError(f"{self.path}: neither a tile archive (bytes 0-7 are not "
                                     "its magic) nor a tile folder")
            self.archive = Archive(self.path)
            self.metadata = self.archive.metadata
            self._tiles = self.archive.tiles()
        else:
            meta = self.path / "tiles.json"
            if not meta.is_file():
                raise ValueError(f"{self.path}: no tiles.json: not a tile folder")
            try:
                self.metadata = json.loads(meta.read_text(encoding="utf-8"),
                                           parse_constant=_no_constant)
            except (ValueError, RecursionError) as e:
                raise ValueError(f"{meta}: not JSON ({e})") from None
            listed = self.metadata.get("tiles") if isinstance(self.metadata, dict) else None
            if not (isinstance(listed, list) and all(
                    isinstance(t, list) and len(t) == 3 and all(_is_int(v, 0) for v in t)
                    for t in listed)):
                raise ValueError(f"{meta}: \"tiles\" must list [z, x, y] triples of "
                                 "non-negative integers")
            self._tiles = [tuple(t) for t in listed]
        where = (f"{self.path}: metadata (byte 28)" if self.archive is not None
                 else f"{self.path / 'tiles.json'}:")
        self.tiling = _check_metadata(self.metadata, where)
        self._held = set(self._tiles)
        for z, x, y in self._tiles:
            if z != self.tiling.zoom or x >= self.tiling.count or y >= self.tiling.count:
                raise ValueError(f"{where} the tiling has zoom {self.tiling.zoom} and "
                                 f"{self.tiling.count} tiles a side, yet tile {z}/{x}/{y} is "
                                 "held")

    def tiles(self) -> list[tuple[int, int, int]]:
        """Every tile held, as (z, x, y)."""
        return list(self._tiles)

    def __contains__(self, zxy) -> bool:
        return tuple(zxy) in self._held

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """The stream of one tile, or None when the map has none there."""
        if (z, x, y) not in self._held:
            return None
        if self.archive is not None:
            return self.archive.tile(z, x, y)
        return (self.path / str(z) / str(x) / f"{y}.pmcdt").read_bytes()

    def decoded(self, z: int, x: int, y: int):
        """The decoded stream of one tile, checked to be that tile of this map (its tile
        member's place and box, its grid); ValueError naming the tile and where it lies."""
        from ..codec import decode

        data = self.tile(z, x, y)
        if data is None:
            raise ValueError(f"{self.path}: no tile {z}/{x}/{y}")
        at = (f"tile {z}/{x}/{y} (byte {self.archive.offset(z, x, y)})"
              if self.archive is not None else f"tile {z}/{x}/{y}")
        try:
            dm = decode(data)
        except ValueError as e:
            raise ValueError(f"{self.path}: {at}: {e}") from None
        t, g = dm.tile, self.metadata["grid"]
        if t is None or (t["z"], t["x"], t["y"]) != (z, x, y) or \
                tuple(t["box"]) != self.tiling.box(x, y):
            raise ValueError(f"{self.path}: {at} is not that tile of the tiling: its stream "
                             f"says {None if t is None else (t['z'], t['x'], t['y'], t['box'])}")
        if (list(dm.grid.origin), list(dm.grid.scale)) != (list(g["origin"]), list(g["scale"])):
            raise ValueError(f"{self.path}: {at} is on the grid {dm.grid.origin}, "
                             f"{dm.grid.scale}, not the map's {g['origin']}, {g['scale']}")
        return dm

    def grid_box(self, bbox_crs) -> tuple[float, float, float, float]:
        """A CRS box in grid coordinates."""
        g = self.metadata["grid"]
        o, s = np.asarray(g["origin"], dtype=np.float64), np.asarray(g["scale"], dtype=np.float64)
        lo = (np.asarray(bbox_crs[:2], dtype=np.float64) - o) / s
        hi = (np.asarray(bbox_crs[2:], dtype=np.float64) - o) / s
        return (float(min(lo[0], hi[0])), float(min(lo[1], hi[1])), float(max(lo[0], hi[0])),
                float(max(lo[1], hi[1])))

    def covering(self, bbox_crs: Any | None = None) -> list[tuple[int, int, int]]:
        """The tiles held that a CRS box touches (every tile without a box)."""
        if bbox_crs is None:
            return self.tiles()
        _k, xs, ys = self.tiling.touching(np.asarray([self.grid_box(bbox_crs)]), margin=0)
        z = self.tiling.zoom
        return [(z, int(x), int(y)) for x, y in zip(xs, ys) if (z, int(x), int(y)) in self]


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _is_int(v: Any, least: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= least


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def _check_metadata(meta: Any, where: str) -> Tiling:
    """The tiling of a tile set's metadata (docs/format.md, "Tile archive"), every member
    checked; ValueError naming the member at fault."""
    def bad(what: str):
        return ValueError(f"{where} {what}")

    if not isinstance(meta, dict) or meta.get("format") != "pmcdt-tiles":
        raise bad('is not of pmcdt tiles (no "format": "pmcdt-tiles")')
    if meta.get("version") != 1:
        raise bad(f"has version {meta.get('version')!r}; this reader knows version 1")
    t, g = meta.get("tiling"), meta.get("grid")
    if not (isinstance(t, dict) and isinstance(t.get("origin"), list)
            and len(t["origin"]) == 2 and all(_is_int(v, 0) for v in t["origin"])):
        raise bad('"tiling" must hold "origin": [ox, oy], non-negative integers')
    if not (_is_int(t.get("size"), 2) and _is_int(t.get("zoom"), 0) and t["zoom"] <= 24):
        raise bad('"tiling" must hold "size" (an integer >= 2) and "zoom" (0 to 24)')
    if not (isinstance(g, dict) and all(
            isinstance(g.get(k), list) and len(g[k]) == 2 and all(_is_num(v) for v in g[k])
            for k in ("origin", "scale")) and 0 not in g["scale"]):
        raise bad('"grid" must hold "origin" and "scale", two finite numbers each (scales '
                  'nonzero)')
    if not (g.get("crs") is None or isinstance(g.get("crs"), str)):
        raise bad('"grid" "crs" must be text or null')
    return Tiling.from_json(t)
