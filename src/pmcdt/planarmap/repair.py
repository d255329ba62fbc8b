"""Repairing a polygon that is invalid once rounded onto the grid, with the compiled build.

What GEOS ``make_valid`` (method "structure") followed by snap rounding on the unit grid
(``set_precision(1.0)``) computes, without either: each ring's region is where it winds
around a point a non-zero number of times; a part covers its shell's region minus its holes'
regions; the parts are unioned.  The polygon's rings are noded on the grid (exactly, or by snap
rounding when they cross off the grid), each ring entered twice, both ways round, as two
features of its own, so that the winding numbers of every fine face tell which rings wind
around it; the covered fine faces dissolve into the result's faces (docs/planar-build.md).
"""

from __future__ import annotations

import numpy as np
import shapely

from .. import _core
from .arrangement import face_polygons, rings_of


def geos_repair(g):
    """GEOS ``make_valid`` (method "structure"), snap rounding on the grid, the polygonal
    part kept: the fall-back, and the reference of the tests."""
    g = shapely.set_precision(shapely.make_valid(g, method="structure", keep_collapsed=False), 1.0)
    if shapely.get_type_id(g) in (shapely.GeometryType.POLYGON,
                                  shapely.GeometryType.MULTIPOLYGON):
        return g
    parts = shapely.get_parts(g)
    parts = parts[np.isin(shapely.get_type_id(parts), (shapely.GeometryType.POLYGON,
                                                       shapely.GeometryType.MULTIPOLYGON))]
    return shapely.union_all(parts) if len(parts) else shapely.Polygon()


def repair_on_grid(g):
    """A valid (Multi)Polygon with integer vertices from an invalid polygonal geometry with
    integer vertices (an empty Polygon when nothing of it has area)."""
    return repair_with_rings(g)[0]


def repair_with_rings(g):
    """`repair_on_grid`, and per ring of ``g`` (in ``shapely.get_rings`` order) whether it
    winds around any area once rounded, as a run of that ring alone would find: known only
    when the noding was exact (snap rounding moves a ring by its neighbours' hot pixels),
    else None."""
    xy, off, _feature, hole = rings_of(np.array([g], dtype=object))
    n_rings = len(off) - 1
    if n_rings == 0:
        return shapely.Polygon(), None
    part = np.cumsum(hole == 0) - 1  # the part of each ring (a shell starts one)
    try:
        h = _winding_build(xy, off, hole)
    except RuntimeError:  # noding that does not settle (never seen): GEOS's repair
        return geos_repair(g), None
    fine = h.fine()
    n_fine = len(fine["area2"])
    face = np.repeat(np.arange(n_fine), np.diff(fine["cover_off"]))
    ring = fine["cover_feature"] // 2  # (face, ring): the ring winds around the face
    shell_of = np.flatnonzero(hole == 0)[part]  # each ring's part's shell
    is_hole = hole.astype(bool)
    # A hole that meets nothing of its shell's region becomes a shell of its own (GEOS's
    # "structure": holes outside their shell are polygons); the others are subtracted.
    # A part whose shell has no area is dropped, holes and all.
    touching = _touching_shell(xy, off, shell_of, is_hole)
    has_area = np.zeros(n_rings, dtype=bool)
    has_area[ring] = True
    lives = None if h.snapped else has_area
    sub = is_hole & touching
    add = is_hole & ~touching & has_area[shell_of]
    key = face.astype(np.int64) * n_rings + part[ring]  # (fine face, part)
    kept = np.setdiff1d(key[~is_hole[ring]], key[sub[ring]]) // n_rings
    covered = np.union1d(kept, face[add[ring]])
    winner = np.full(n_fine, -1, dtype=np.int32)
    winner[covered] = 0
    r = h.dissolve(winner)
    mine = r["face_feature"] == 0
    if not mine.any():
        return shapely.Polygon(), lives
    faces = face_polygons(r["points"].astype(np.int64), r["segments"].astype(np.int64),
                          r["segment_faces"], len(mine))[mine]
    return (faces[0] if len(faces) == 1 else shapely.MultiPolygon(list(faces))), lives


def winds_any_area(ring):
    """Whether a one-ring polygon with integer vertices winds around any area (its repair is
    not empty), from the compiled build without dissolving."""
    xy, off, _feature, hole = rings_of(np.array([ring], dtype=object))
    if len(off) == 1:
        return False
    try:
        return bool(len(_winding_build(xy, off, hole).fine()["cover_feature"]))
    except RuntimeError:
        r = geos_repair(ring)
        return not (r.is_empty or r.area <= 0)


def _winding_build(xy, off, hole):
    """The compiled build of every ring entered twice, features 2r and 2r + 1: ring r as a
    shell, and reversed as a hole (the build turns a shell counter-clockwise and a hole
    clockwise by their signed areas: the two copies run opposite ways, even when the area is
    zero); a positive winding of either around a face is a non-zero winding of the ring."""
    n_rings = len(off) - 1
    twice = np.repeat(np.arange(n_rings), 2)
    xy2 = np.concatenate([xy[off[r]:off[r + 1]][::-1 if c else 1]
                          for r, c in zip(twice, np.tile([0, 1], n_rings))])
    off2 = np.r_[0, np.cumsum(np.diff(off)[twice])].astype(np.int64)
    return _core.planar_arrangement(np.ascontiguousarray(xy2, dtype=np.int32), off2,
                                    np.arange(2 * n_rings, dtype=np.int32),
                                    np.tile(np.array([0, 1], dtype=np.uint8), n_rings),
                                    2 * n_rings, False)


def _winds(ring_xy, pts):
    """Whether a closed ring winds around each point a non-zero number of times (exact, in
    integers; points on the ring are never asked)."""
    a, b = ring_xy[:-1].astype(np.int64), ring_xy[1:].astype(np.int64)
    px, py = pts[:, 0:1].astype(np.int64), pts[:, 1:2].astype(np.int64)
    cross = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (px - a[:, 0]) * (b[:, 1] - a[:, 1])
    up = (a[:, 1] <= py) & (b[:, 1] > py) & (cross > 0)
    down = (a[:, 1] > py) & (b[:, 1] <= py) & (cross < 0)
    return (up.sum(axis=1) - down.sum(axis=1)) != 0


def _touching_shell(xy, off, shell_of, is_hole):
    """Per ring: for a hole, whether its region meets its shell's (closed sets, before any
    rounding, as GEOS classifies holes): the rings meet, or one winds around a vertex of the
    other."""
    out = np.zeros(len(is_hole), dtype=bool)
    for j in np.flatnonzero(is_hole):
        h, s = xy[off[j]:off[j + 1]], xy[off[shell_of[j]]:off[shell_of[j] + 1]]
        if len(h) < 2 or len(s) < 2:
            continue
        out[j] = bool(shapely.intersects(shapely.linestrings(h), shapely.linestrings(s))
                      or _winds(s, h[:1]).any() or _winds(h, s[:1]).any())
    return out
