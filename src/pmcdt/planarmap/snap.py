"""Snapping near-coincident borders (a border digitized twice) before noding.

Features are processed in order; each one is snapped to the already final
features whose boxes come within the tolerance:

1. its vertices within the tolerance of a neighbour vertex move onto it, and
   neighbour vertices within the tolerance of its segments are inserted
   (GEOS ``snap``);
2. its remaining vertices within the tolerance of a neighbour's border move
   to the nearest grid point of that border, so that noding (which snaps
   segments through every vertex within half a cell) merges the two borders.

Each feature is snapped only to earlier ones, so a shared border ends up as
the earlier feature's line and the result does not depend on anything but
the feature order.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from .report import Snapping


def _keys(c: np.ndarray) -> np.ndarray:
    c = np.rint(c).astype(np.int64)
    return c[:, 0] * (1 << 31) + c[:, 1]


def snap_polygons(polys: NDArray[np.object_], tolerance: float,
                  progress=None) -> tuple[NDArray[np.object_], Snapping]:
    """Snap each polygon (grid coordinates, integer vertices) to its predecessors.

    Parameters
    ----------
    polys : ndarray of shapely polygons
        Valid polygons with integer vertices, in feature order.
    tolerance : float
        Distance in grid cells.
    progress : callable or None
        Wraps an iterable in a progress bar.

    Returns
    -------
    snapped : ndarray of shapely geometries
        Still to be made valid and rounded again by the caller.
    stats : Snapping
    """
    stats = Snapping(tolerance=float(tolerance))
    out = polys.copy()
    if tolerance <= 0 or len(polys) == 0:
        return out, stats
    tree = shapely.STRtree(polys)
    left, right = tree.query(polys, predicate="dwithin", distance=tolerance)
    order = np.argsort(left, kind="stable")
    left, right = left[order], right[order]
    starts = np.searchsorted(left, np.arange(len(polys)))
    ends = np.searchsorted(left, np.arange(len(polys)), side="right")
    rng = range(len(polys)) if progress is None else progress(range(len(polys)))
    for k in rng:
        nb = right[starts[k]:ends[k]]
        nb = nb[nb < k]
        if not len(nb):
            continue
        ref_lines = shapely.union_all(shapely.boundary(out[nb]))
        ref_pts = shapely.multipoints(shapely.get_coordinates(ref_lines))
        g = out[k]
        before = shapely.get_coordinates(g)
        g = shapely.snap(g, ref_pts, tolerance)
        # Step 2: vertices near a neighbour's border but no vertex of it.
        c = shapely.get_coordinates(g)
        pts = shapely.points(c)
        d = shapely.distance(pts, ref_lines)
        move = (d > 0) & (d <= tolerance)
        if move.any():
            proj = shapely.line_interpolate_point(
                ref_lines, shapely.line_locate_point(ref_lines, pts[move]))
            c = c.copy()
            c[move] = np.rint(shapely.get_coordinates(proj))
            g = shapely.set_coordinates(g, c)
        after = shapely.get_coordinates(g)
        kb, ka = _keys(before), _keys(after)
        moved = int(np.count_nonzero(~np.isin(kb, ka)))
        inserted = int(np.count_nonzero(~np.isin(ka, kb))) - 0
        if moved or inserted:
            stats.features_changed += 1
            stats.vertices_moved += moved
            stats.vertices_inserted += max(0, inserted - moved)
        out[k] = g
    return out, stats
