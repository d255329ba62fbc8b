"""Choosing the grid (docs/design.md) and rounding the polygons onto it."""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray

from ..io.layer import TopoGrid
from .model import GRID_LIMIT, Grid
from .repair import repair_with_rings, winds_any_area

#: Cells kept free around the data on each side (room for the conforming step).
MARGIN = 1 << 20
#: Bits of the data extent for the default grid of inputs on no common step:
#: one bit below the 30 of the grid, so the data never fills the whole grid.
DEFAULT_BITS = 29
#: Tolerance, in cells, under which an input coordinate counts as on the grid.
ON_GRID_TOL = 1e-6


#: The lossless steps tried, coarse to fine: ``(step, 1 / step, kind)``.
STEPS = [(1.0, 1.0, "integer")] + sorted(
    [(10.0 ** -d, 10.0 ** d, "decimal") for d in range(1, 16)]
    + [(2.0 ** -k, 2.0 ** k, "binary") for k in range(1, 60)], key=lambda c: -c[0])


def lossless_witnesses(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """A few of the coordinates that decide `find_lossless_step`: the extremes, and for each
    step one coordinate pair not on it.  The step found for the witnesses of several batches
    together is the step found for all their coordinates (the grid needs no whole map)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if not len(xy):
        return xy
    rows = [int(np.argmin(xy[:, 0])), int(np.argmax(xy[:, 0])), int(np.argmin(xy[:, 1])),
            int(np.argmax(xy[:, 1]))]
    def off(q: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.flatnonzero(~(np.abs(q) < 2.0 ** 44).all(axis=1)
                              | (np.abs(q - np.rint(q)) > ON_GRID_TOL).any(axis=1))

    for _step, mult, _kind in STEPS:
        # A witness found already is often off this step too: then no scan of every row.
        if len(off(xy[rows] * mult)):
            continue
        hit = off(xy * mult)
        if len(hit):
            rows.append(int(hit[0]))
    return xy[sorted(set(rows))]


def _extent_cells(lo: np.ndarray, hi: np.ndarray, step: float) -> float:
    return float(np.max((hi - lo) / step))


#: Coordinates taken at a time by the whole-map checks (bounds their temporary arrays).
CHUNK = 1 << 20


def _chunks(v: np.ndarray):
    return (v[k:k + CHUNK] for k in range(0, len(v), CHUNK))


def _on_step(v: np.ndarray, mult: float) -> bool:
    """Whether every value is an integer multiple of ``1 / mult`` (within tolerance)."""
    for c in _chunks(v):
        q = c * mult
        if not np.all(np.abs(q) < 2.0 ** 44):  # beyond this, float rounding fakes integers
            return False
        if not np.all(np.abs(q - np.rint(q)) <= ON_GRID_TOL):
            return False
    return True


def find_lossless_step(xy: NDArray[np.float64], max_cells: int) -> tuple[float, str] | None:
    """The coarsest step, 1 or finer, on which every coordinate lies.

    Steps tried: ``10**-d`` (decimal data) and ``2**-k`` (binary fractions, e.g.
    float32 shapefiles), coarse to fine, as long as the data extent stays
    below ``max_cells`` cells.

    Returns
    -------
    (step, kind) or None
        ``kind`` is ``"integer"``, ``"decimal"`` or ``"binary"``.

    Examples
    --------
    >>> import numpy as np
    >>> find_lossless_step(np.array([[0.25, 1.5], [3.0, 2.75]]), 2**29)
    (0.25, 'binary')
    >>> find_lossless_step(np.array([[0.1, 1.3], [3.0, 2.7]]), 2**29)
    (0.1, 'decimal')
    """
    if len(xy) == 0:
        return (1.0, "integer")
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    sample = xy[:: max(1, len(xy) // 4096)]  # most steps fail on a few thousand coordinates
    for step, mult, kind in STEPS:
        if _extent_cells(lo, hi, step) >= max_cells:
            return None
        if not (_on_step(sample, mult) and _on_step(lo, mult) and _on_step(hi, mult)):
            continue
        if _on_step(xy[:, 0], mult) and _on_step(xy[:, 1], mult):
            return step, kind
    return None


def _aligned_origin(lo: np.ndarray, hi: np.ndarray, step: float) -> tuple[float, float]:
    """An origin on the step's own lattice with the data well inside the grid."""
    out = []
    for a, b in zip(lo, hi, strict=False):
        cells = int(math.ceil((b - a) / step))
        margin = min(MARGIN, max(0, (GRID_LIMIT - 1 - cells) // 2))
        out.append((math.floor(a / step) - margin) * step)
    return (out[0], out[1])


def choose_grid(xy: NDArray[np.float64], topo: TopoGrid | None = None,
                precision: float | None = None, bits: int | None = None) -> Grid:
    """Choose the grid for a layer's coordinates.

    Parameters
    ----------
    xy : ndarray, shape (M, 2)
        Every input coordinate (CRS units, or TopoJSON integers when ``topo``).
    topo : TopoGrid or None
        A TopoJSON transform: its grid is kept as it is (lossless).
    precision : float or None
        Cell size in CRS units.
    bits : int or None
        Make the data extent span fewer than ``2**bits`` cells, with the
        finest power-of-two cell size that does.

    Default (neither): the coarsest lossless step (integer, decimal or binary
    fraction) when the data then fits with room around it, else ``bits=29``.

    Raises
    ------
    ValueError
        If both ``precision`` and ``bits`` are given, or the grid does not fit
        in ``2**30`` cells per axis.

    Examples
    --------
    >>> import numpy as np
    >>> g = choose_grid(np.array([[0.0, 0.0], [10.0, 5.0]]))
    >>> g.method, g.scale, g.lossless
    ('integer', (1.0, 1.0), True)
    """
    if precision is not None and bits is not None:
        raise ValueError("give precision or bits, not both")
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) and not np.isfinite(xy).all():
        raise ValueError("coordinates contain NaN or infinite values")
    lo = xy.min(axis=0) if len(xy) else np.zeros(2)
    hi = xy.max(axis=0) if len(xy) else np.zeros(2)
    if topo is not None:
        # The integers before the transform ARE the grid.  Shift by whole cells
        # only if they leave [0, 2**30) (never for us-atlas / world-atlas).
        shift = np.where(lo < 0, lo, 0) + np.where(hi >= GRID_LIMIT, hi - GRID_LIMIT + 1, 0)
        if np.any(hi - lo >= GRID_LIMIT):
            raise ValueError("TopoJSON coordinates span more than 2**30 cells")
        origin = (topo.translate[0] + shift[0] * topo.scale[0],
                  topo.translate[1] + shift[1] * topo.scale[1])
        return Grid(origin, topo.scale, lossless=True, method="topojson")
    if precision is not None:
        if not (precision > 0 and math.isfinite(precision)):
            raise ValueError(f"precision must be a positive cell size, got {precision!r}")
        step, method = float(precision), "precision"
        if _extent_cells(lo, hi, step) >= GRID_LIMIT - 2:
            need = math.ceil(math.log2(max(_extent_cells(lo, hi, step), 2)))
            raise ValueError(
                f"precision {precision:g} needs {need} bits for this data extent; the grid has 30:"
                f" use a coarser precision (at least {float(np.max(hi - lo)) / 2**29:.3g})")
    elif bits is not None:
        if not (isinstance(bits, (int, np.integer)) and 1 <= bits <= 30):
            raise ValueError(f"bits must be an integer in 1..30, got {bits!r}")
        step, method = _binary_step(lo, hi, int(bits)), "bits"
    else:
        found = find_lossless_step(xy, (GRID_LIMIT - 2 * MARGIN) if len(xy) else GRID_LIMIT)
        if found is not None:
            step, method = found
        else:
            step, method = _binary_step(lo, hi, DEFAULT_BITS), "finest"
    origin = _aligned_origin(lo, hi, step)
    grid = Grid(origin, (step, step), lossless=False, method=method)
    err = quantization_error(grid, xy)
    lossless = err <= ON_GRID_TOL * step + 8 * np.spacing(float(np.max(np.abs(xy))) if len(xy)
                                                         else 0.0)
    return Grid(origin, (step, step), lossless=bool(lossless), method=method,
                max_error=0.0 if lossless else err)


def _binary_step(lo: np.ndarray, hi: np.ndarray, bits: int) -> float:
    extent = float(np.max(hi - lo))
    if extent <= 0:
        return 1.0
    step = 2.0 ** math.ceil(math.log2(extent / ((1 << bits) - 1)))
    while extent / step >= (1 << bits) - 1:
        step *= 2
    return step


def quantization_error(grid: Grid, xy: NDArray[np.float64]) -> float:
    """Largest per-axis distance (CRS units) between a coordinate and its grid point."""
    if len(xy) == 0:
        return 0.0
    return max(float(np.max(np.abs(grid.to_crs_coords(grid.from_crs_coords(c)) - c)))
               for c in _chunks(xy))


def grid_transform(grid: Grid, topo: bool, shift=None):
    """The coordinate map into grid units (still floats, not yet rounded): none for TopoJSON
    integers (which are grid units) unless they are shifted by whole cells.  It takes an
    optional ``out`` (the input itself: transformed in place)."""
    if topo:
        if shift is None or not np.any(shift):
            return None
        return lambda c, out=None: np.subtract(c, shift, out=out)
    o, s = np.asarray(grid.origin), np.asarray(grid.scale)
    return lambda c, out=None: np.divide(np.subtract(c, o, out=out), s, out=out)


def to_grid(geoms: NDArray[np.object_], grid: Grid, topo: bool) -> NDArray[np.object_]:
    """Geometries in grid units (still floats, not yet rounded)."""
    f = grid_transform(grid, topo)
    return geoms if f is None else shapely.transform(geoms, f)


def round_polygons(geoms: NDArray[np.object_], repaired: list | None = None,
                   to_grid=None, in_place: NDArray[np.float64] | None = None
                   ) -> NDArray[np.object_]:
    """Round polygons onto the unit grid, each made valid.

    Vertices are rounded to the nearest grid point; a polygon that is then
    invalid (self-touching, crossing rings) is repaired by the compiled build
    (`repair.repair_on_grid`: GEOS ``make_valid`` method "structure", exteriors
    unioned, holes subtracted, then snap rounding on the grid), so every result
    is valid with integer vertices.  A ring that collapses (fewer than three distinct points, zero
    area) disappears; a feature all of whose rings collapse becomes empty.
    ``to_grid`` (optional) maps coordinates into grid units first, in the same
    pass (no copy of the map in grid units is kept).
    `repaired`, if given, receives ``(index, stage, reason, before, lives)`` per repaired
    polygon: stage "input" when it was invalid before rounding, else "grid";
    ``before`` is the polygon in grid units before rounding; ``lives`` per ring of it whether
    it keeps any area on the grid, or None when unknown (`repair.repair_with_rings`).
    Only these polygons can have lost rings or area.
    ``in_place``: the 2D coordinates of ``geoms`` (as ``shapely.get_coordinates`` gives
    them, float64), from a caller that owns the geometries: they are rounded in place, without
    a second copy of the map, and ``in_place`` itself becomes grid units; the polygons before
    rounding are rebuilt only for those repaired.
    """
    if in_place is not None:
        grid_xy = in_place if to_grid is None else to_grid(in_place, out=in_place)
        shapely.set_coordinates(geoms, np.rint(grid_xy))
        out = geoms
    elif to_grid is None:
        out = shapely.transform(geoms, np.rint)
    else:
        out = shapely.transform(geoms, lambda c: np.rint(to_grid(c)))
    bad = np.flatnonzero(~shapely.is_valid(out))
    if repaired is not None and len(bad):
        if in_place is not None:
            off = np.r_[0, np.cumsum(shapely.get_num_coordinates(out))]
            before = shapely.transform(out[bad], lambda c: np.concatenate(
                [grid_xy[off[k]:off[k + 1]] for k in bad]))
        else:
            before = geoms[bad] if to_grid is None else shapely.transform(geoms[bad], to_grid)
        valid_before = shapely.is_valid(before)
        # GEOS's reason for the stage that broke it (each asked only of the polygons it names).
        reason_of = np.empty(len(bad), dtype=object)
        reason_of[valid_before] = shapely.is_valid_reason(out[bad[valid_before]])
        reason_of[~valid_before] = shapely.is_valid_reason(before[~valid_before])
    lives = []
    for k in bad:
        out[k], ring_lives = repair_with_rings(out[k])
        lives.append(ring_lives)
    if repaired is not None and len(bad):
        for k, ok, why, g, rl in zip(bad.tolist(), valid_before.tolist(), reason_of.tolist(),
                                     before, lives):
            repaired.append((k, "grid" if ok else "input", why, g, rl))
    return out


def count_rings(geoms: NDArray[np.object_]) -> NDArray[np.int64]:
    """Rings (exteriors and holes) of each polygonal geometry."""
    parts, idx = shapely.get_parts(geoms, return_index=True)
    per_part = 1 + shapely.get_num_interior_rings(parts)
    return np.bincount(idx, weights=per_part, minlength=len(geoms)).astype(np.int64)


def collapsed_rings(grid_geom, lives=None) -> tuple[int, float]:
    """Rings of one geometry that vanish on the grid, and their area (grid cells).
    ``lives``: per ring whether it keeps area, when its repair knew (else each ring is
    rounded and repaired alone)."""
    rings = shapely.get_rings(shapely.get_parts(grid_geom))
    polys = shapely.polygons(rings)
    if lives is not None and len(lives) == len(polys):
        gone = ~np.asarray(lives, dtype=bool)
    else:  # each ring alone: rounded, it keeps area when valid, else if it winds around any
        r = shapely.transform(polys, np.rint)
        gone = ~shapely.is_valid(r)
        gone[gone] = [not winds_any_area(g) for g in r[gone]]
    return int(gone.sum()), float(shapely.area(polys[gone]).sum())
