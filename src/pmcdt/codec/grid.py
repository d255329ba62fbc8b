"""The integer grid a map lives on: grid indices <-> CRS coordinates (docs/design.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Grid:
    """The integer grid of docs/design.md: ``x = origin_x + i * scale_x``.

    Attributes
    ----------
    origin : tuple of float
        CRS coordinates of grid index ``(0, 0)``.
    scale : tuple of float
        Cell size along x and y, in CRS units (TopoJSON grids may differ per axis).
    crs : str or None
        ``"EPSG:<code>"``, a WKT string, or None when the source does not say.
    lossless : bool
        True when every input coordinate lies on a grid point (up to 1e-6 of a
        cell plus floating-point rounding), so nothing moved in quantization.
    method : str
        How the grid was chosen: ``"topojson"`` (the topology's own transform),
        ``"integer"``, ``"decimal"``, ``"binary"`` (a lossless common step found
        in the input), ``"precision"``, ``"bits"``, or ``"finest"`` (the
        default for inputs on no usable common step); ``"stream"`` for the grid
        of a decoded stream.
    max_error : float
        Largest distance an input coordinate moved, per axis, in CRS units.
    """

    origin: tuple[float, float]
    scale: tuple[float, float]
    crs: str | None = None
    lossless: bool = True
    method: str = "integer"
    max_error: float = 0.0

    def to_crs_coords(self, ij: ArrayLike) -> NDArray[np.float64]:
        """Grid indices to CRS coordinates, ``origin + i * scale``.

        Examples
        --------
        >>> Grid((10.0, 20.0), (0.5, 0.25)).to_crs_coords([[2, 4]])
        array([[11., 21.]])
        """
        a = np.asarray(ij, dtype=np.float64)
        return np.asarray(self.origin) + a * np.asarray(self.scale)

    def from_crs_coords(self, xy: ArrayLike) -> NDArray[np.int64]:
        """CRS coordinates to the nearest grid indices (half-way cases to even).

        Examples
        --------
        >>> Grid((10.0, 20.0), (0.5, 0.25)).from_crs_coords([[11.1, 21.0]])
        array([[2, 4]])
        """
        a = np.asarray(xy, dtype=np.float64)
        return np.rint((a - np.asarray(self.origin)) / np.asarray(self.scale)).astype(np.int64)

    @property
    def cell_area(self) -> float:
        """Area of one grid cell in CRS units squared."""
        return float(self.scale[0] * self.scale[1])

    def __str__(self) -> str:
        state = "lossless" if self.lossless else f"max error {self.max_error:.3g}"
        return (f"grid {self.method}: origin ({self.origin[0]:.17g}, {self.origin[1]:.17g}),"
                f" cell ({self.scale[0]:.17g}, {self.scale[1]:.17g}), {state},"
                f" crs {self.crs or 'unknown'}")
