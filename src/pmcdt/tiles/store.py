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
                    raise ValueError(f"{self.path}: neither a tile archive nor a tile folder")
            self.archive = Archive(self.path)
            self.metadata = self.archive.metadata
            self._tiles = self.archive.tiles()
        else:
            meta = self.path / "tiles.json"
            if not meta.is_file():
                raise ValueError(f"{self.path}: no tiles.json: not a tile folder")
            self.metadata = json.loads(meta.read_text())
            self._tiles = [tuple(t) for t in self.metadata["tiles"]]
        if self.metadata.get("format") != "pmcdt-tiles":
            raise ValueError(f"{self.path}: the metadata is not of pmcdt tiles")
        self.tiling = Tiling.from_json(self.metadata["tiling"])
        self._held = set(self._tiles)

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
