"""The tiling: a quadtree of square tiles on the map's integer grid (docs/tiles.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..planarmap.model import GRID_LIMIT

#: Smallest tile side in cells: a tile line needs a free grid point between two corners.
MIN_TILE_SIZE = 2


@dataclass(frozen=True)
class Tiling:
    """Tiles ``(x, y)`` of zoom `zoom`, each `size` cells square, from grid point `origin`.

    Tile ``(x, y)`` is the closed box ``[ox + x*size, ox + (x+1)*size] x [oy + y*size,
    oy + (y+1)*size]`` of grid coordinates (clamped to the grid), so neighbours share their
    border line; ``y`` grows with the grid's y.  Tile ``(x, y)`` of zoom ``z`` is the union of
    the four tiles ``(2x + i, 2y + j)`` of zoom ``z + 1`` with half its size.

    Examples
    --------
    >>> t = Tiling.of_extent((100, 100), (1100, 600), zoom=2)
    >>> t.size, t.box(1, 0)
    (250, (350, 100, 600, 350))
    """

    origin: tuple[int, int]
    size: int
    zoom: int

    @classmethod
    def of_extent(cls, lo, hi, zoom: int | None = None, tile_size: int | None = None) -> Tiling:
        """The tiling of a grid extent: `zoom` cuts it into ``2^zoom`` tiles a side, or
        tiles of `tile_size` cells at the zoom that covers the extent."""
        lo = (int(lo[0]), int(lo[1]))
        side = max(int(hi[0]) - lo[0], int(hi[1]) - lo[1], 1)
        if (zoom is None) == (tile_size is None):
            raise ValueError("give one of zoom and tile_size")
        if zoom is not None:
            if not (isinstance(zoom, (int, np.integer)) and 0 <= zoom <= 24):
                raise ValueError(f"zoom must be an integer in 0..24, got {zoom!r}")
            size = max(MIN_TILE_SIZE, -(-side // (1 << int(zoom))))
            return cls(lo, int(size), int(zoom))
        if not (isinstance(tile_size, (int, np.integer)) and tile_size >= MIN_TILE_SIZE):
            raise ValueError(f"tile_size must be an integer of at least {MIN_TILE_SIZE} cells,"
                             f" got {tile_size!r}")
        z = max(0, math.ceil(math.log2(side / tile_size))) if side > tile_size else 0
        return cls(lo, int(tile_size), int(z))

    @property
    def count(self) -> int:
        """Tiles along each axis."""
        return 1 << self.zoom

    def box(self, x: int, y: int) -> tuple[int, int, int, int]:
        """The closed box ``(x0, y0, x1, y1)`` of tile ``(x, y)`` in grid coordinates."""
        ox, oy = self.origin
        s, top = self.size, GRID_LIMIT - 1
        return (min(ox + x * s, top), min(oy + y * s, top),
                min(ox + (x + 1) * s, top), min(oy + (y + 1) * s, top))

    def boxes(self, x: NDArray[np.integer], y: NDArray[np.integer]) -> NDArray[np.int64]:
        """`box` of many tiles at once: ``(len(x), 4)`` int64.

        >>> Tiling((100, 100), 250, 2).boxes(np.array([1]), np.array([0])).tolist()
        [[350, 100, 600, 350]]
        """
        x, y = np.asarray(x, dtype=np.int64), np.asarray(y, dtype=np.int64)
        ox, oy = self.origin
        s = self.size
        out = np.stack([ox + x * s, oy + y * s, ox + (x + 1) * s, oy + (y + 1) * s], axis=1)
        return np.minimum(out, GRID_LIMIT - 1)

    def touching(self, bounds: NDArray[np.float64], margin: float = 1.0):
        """For boxes ``(xmin, ymin, xmax, ymax)`` (grid units, floats), the tiles each one
        touches when grown by `margin` cells: ``(box_index, x, y)`` int64 arrays."""
        b = np.asarray(bounds, dtype=np.float64).reshape(-1, 4)
        ox, oy, s, n = self.origin[0], self.origin[1], self.size, self.count
        # A point on a tile line belongs to both neighbours: floor and ceil of the division.
        x0 = np.clip(np.ceil((b[:, 0] - margin - ox) / s) - 1, 0, n - 1).astype(np.int64)
        x1 = np.clip(np.floor((b[:, 2] + margin - ox) / s), 0, n - 1).astype(np.int64)
        y0 = np.clip(np.ceil((b[:, 1] - margin - oy) / s) - 1, 0, n - 1).astype(np.int64)
        y1 = np.clip(np.floor((b[:, 3] + margin - oy) / s), 0, n - 1).astype(np.int64)
        nx, ny = x1 - x0 + 1, y1 - y0 + 1
        per = nx * ny
        idx = np.repeat(np.arange(len(b)), per)
        k = np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per)
        xs = x0[idx] + k % nx[idx]
        ys = y0[idx] + k // nx[idx]
        return idx, xs, ys

    def to_json(self) -> dict:
        return {"origin": list(self.origin), "size": self.size, "zoom": self.zoom}

    @classmethod
    def from_json(cls, d: dict) -> Tiling:
        return cls((int(d["origin"][0]), int(d["origin"][1])), int(d["size"]), int(d["zoom"]))
