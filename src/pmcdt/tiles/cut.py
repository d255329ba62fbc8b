"""Cutting a planar map to a tile's box on grid lines, with exact seams (docs/tiles.md).

A map segment crossing a tile line meets it at a rational point.  The tile keeps the
segment's piece up to a *cut node*, a grid point on that line, flagged in the tile's stream
so that stitching straightens the chain back into the segment.  The cut nodes of one line
are a function of what lies on that line only (the crossings, the map vertices and the map
segments along it), so both tiles that share the line choose the same ones.  Rounding must
not change the map's topology: the cut nodes keep the crossings' order and stay off every
vertex and segment on the line, and the cut map is then validated exactly (no crossing, one
feature per face); a tile whose cut cannot be made safely is an error naming the segment.
"""

from __future__ import annotations

import bisect
import hashlib
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import shapely
from numpy.typing import NDArray

from ..geometry import edge_keys, keys_in, point_keys, unique_keys
from ..planarmap.model import Features, PlanarMap
from .faces import face_sides

#: The four sides of a box: the line's fixed axis, which end of the box, and on which hand
#: of the side walked in increasing coordinate the tile's inside lies (0: left, 1: right).
SIDES = {"W": (0, 0, 1), "E": (0, 1, 0), "S": (1, 0, 0), "N": (1, 1, 1)}


class CutError(ValueError):
    """A tile cannot be cut on its grid lines without changing the map's topology."""


@dataclass
class TileCut:
    """A planar map cut to one tile's box.

    Attributes
    ----------
    planar_map : PlanarMap or None
        The map inside the box (None when no feature covers any of it).
    cuts : (K, 2) int64
        The nodes the cut added (cut nodes on the tile lines, box corners): not map vertices.
    sides : dict of str to str
        Per side ``W, E, S, N``, a digest of what crosses and lies on it; the tiles on both
        sides of a line must agree on it.
    border : (B, 4) int64
        The stretches of the box's border that are map edges of the tile only (a feature
        inside, the tile's outside beyond), as ``x0, y0, x1, y1``: there the feature goes on
        into the neighbouring tile.
    """

    planar_map: PlanarMap | None
    cuts: NDArray[np.int64]
    sides: dict[str, str] = field(default_factory=dict)
    border: NDArray[np.int64] = field(default_factory=lambda: np.empty((0, 4), np.int64))


def _clip(p, q, box):
    """Liang-Barsky in exact rationals: the parameter range of segment p->q in the box."""
    x0, y0, x1, y1 = box
    d = (q[0] - p[0], q[1] - p[1])
    t0, t1 = Fraction(0), Fraction(1)
    for pk, qk in ((-d[0], p[0] - x0), (d[0], x1 - p[0]), (-d[1], p[1] - y0), (d[1], y1 - p[1])):
        if pk == 0:
            if qk < 0:
                return None
            continue
        r = Fraction(qk, pk)
        if pk < 0:
            t0 = max(t0, r)
        else:
            t1 = min(t1, r)
    return (t0, t1) if t0 < t1 else None


def _point(p, q, t) -> tuple[Fraction, Fraction]:
    return (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))


class _Side:
    """What lies on one side of the box: blocked grid positions along it and crossings."""

    def __init__(self, lo: int, hi: int):
        self.lo, self.hi = lo, hi
        self.blocked: list[tuple[int, int]] = [(lo, lo), (hi, hi)]
        self.crossings: dict[Fraction, tuple] = {}  # position -> the segment, for messages

    def assign(self) -> dict[Fraction, int]:
        """Grid positions for the crossings: in their order, distinct, each between the same
        blocked positions as its crossing, as near to it as that allows."""
        spans = sorted(self.blocked)
        merged: list[list[int]] = []
        for a, b in spans:
            if merged and a <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        starts = [m[0] for m in merged]
        gaps: dict[int, list[Fraction]] = {}
        for c in sorted(self.crossings):
            g = bisect.bisect_right(starts, int(c)) - 1
            gaps.setdefault(g, []).append(c)
        out: dict[Fraction, int] = {}
        for g, cs in gaps.items():
            g_lo, g_hi = merged[g][1], merged[g + 1][0]
            n = len(cs)
            if n > g_hi - g_lo - 1:
                seg = self.crossings[cs[0]]
                raise CutError(f"{n} map segments cross a tile line between grid points "
                               f"{g_lo} and {g_hi} (segment {seg[0]}-{seg[1]} among them), "
                               "too close to give each a cut node: use larger tiles "
                               "(--tile-size or a lower --zoom)")
            prev = g_lo
            for i, c in enumerate(cs):
                near = int(np.floor(c + Fraction(1, 2)))
                pos = min(max(near, g_lo + 1 + i, prev + 1), g_hi - n + i)
                out[c] = prev = pos
        return out

    def digest(self, assigned: dict[Fraction, int]) -> str:
        text = repr((sorted(set(self.blocked)),
                     sorted((str(c), assigned[c]) for c in self.crossings)))
        return hashlib.sha1(text.encode()).hexdigest()


def _sides(box) -> dict[str, _Side]:
    x0, y0, x1, y1 = box
    return {"W": _Side(y0, y1), "E": _Side(y0, y1), "S": _Side(x0, x1), "N": _Side(x0, x1)}


def _side_of(pt, box) -> list[str]:
    """The sides a boundary point lies on."""
    x0, y0, x1, y1 = box
    return [s for s, ok in (("W", pt[0] == x0), ("E", pt[0] == x1), ("S", pt[1] == y0),
                            ("N", pt[1] == y1)) if ok]


def cut_to_box(pm: PlanarMap, box: tuple[int, int, int, int], check: bool = True) -> TileCut:
    """The part of a planar map inside a closed box of grid coordinates.

    Parameters
    ----------
    pm : PlanarMap
        A map built from (at least) every feature whose box touches `box`.
    box : (x0, y0, x1, y1)
        Integers, ``x0 < x1``, ``y0 < y1``.
    check : bool
        Validate the cut map exactly (`PlanarMap.check`).

    Raises
    ------
    CutError
        When cut nodes cannot keep the map's topology.
    """
    x0, y0, x1, y1 = (int(v) for v in box)
    P, S, SF = pm.points, pm.segments, pm.segment_faces
    inside = (P[:, 0] >= x0) & (P[:, 0] <= x1) & (P[:, 1] >= y0) & (P[:, 1] <= y1)
    keep = inside[S[:, 0]] & inside[S[:, 1]]
    lo, hi = np.minimum(P[S[:, 0]], P[S[:, 1]]), np.maximum(P[S[:, 0]], P[S[:, 1]])
    cand = np.flatnonzero(~keep & (lo[:, 0] <= x1) & (hi[:, 0] >= x0) & (lo[:, 1] <= y1)
                          & (hi[:, 1] >= y0))
    sides = _sides(box)
    # Vertices and kept segments on the box's lines block those grid positions.
    for name, (axis, end, _inner) in SIDES.items():
        line = (x0, x1)[end] if axis == 0 else (y0, y1)[end]
        on = inside & (P[:, axis] == line)
        sides[name].blocked += [(int(v), int(v)) for v in P[on, 1 - axis]]
        both = keep & on[S[:, 0]] & on[S[:, 1]]
        for a, b in P[S[both]][:, :, 1 - axis].tolist():
            sides[name].blocked.append((min(a, b), max(a, b)))

    pieces = []  # (start, end, segment row) with Fraction end points
    for s in cand.tolist():
        p, q = P[S[s, 0]].tolist(), P[S[s, 1]].tolist()
        span = _clip(p, q, (x0, y0, x1, y1))
        if span is None:
            continue
        ends = [_point(p, q, t) for t in span]
        for pt in ends:
            on = _side_of(pt, (x0, y0, x1, y1))
            if pt[0].denominator == 1 and pt[1].denominator == 1:
                for name in on:  # an exact crossing at a grid point is the cut node itself
                    axis = SIDES[name][0]
                    v = int(pt[1 - axis])
                    sides[name].blocked.append((v, v))
            else:
                name = on[0]
                sides[name].crossings[pt[1 - SIDES[name][0]]] = (p, q)
        if ends[0][0] == ends[1][0] or ends[0][1] == ends[1][1]:
            # A piece along a box line blocks the positions it covers.
            for name in set(_side_of(ends[0], box)) & set(_side_of(ends[1], box)):
                axis = SIDES[name][0]
                a, b = sorted(int(e[1 - axis]) for e in ends)
                sides[name].blocked.append((a, b))
        pieces.append((ends, s))
    assigned = {name: side.assign() for name, side in sides.items()}

    def node(pt) -> tuple[int, int]:
        if pt[0].denominator == 1 and pt[1].denominator == 1:
            return (int(pt[0]), int(pt[1]))
        name = _side_of(pt, box)[0]
        axis = SIDES[name][0]
        pos = assigned[name][pt[1 - axis]]
        return (int(pt[0]), pos) if axis == 0 else (pos, int(pt[1]))

    seg_xy = [P[S[keep]].reshape(-1, 4)]
    seg_known = [SF[keep].astype(np.int64)]
    piece_rows = []
    for ends, s in pieces:
        a, b = node(ends[0]), node(ends[1])
        if a != b:
            piece_rows.append([*a, *b])
            seg_known.append(SF[s:s + 1].astype(np.int64))
    if piece_rows:
        seg_xy.append(np.asarray(piece_rows, dtype=np.int64))
    seg_xy, seg_known = _outside_is_empty(np.concatenate(seg_xy), np.concatenate(seg_known),
                                          box)
    border = _border_segments(sides, assigned, box)
    tile = _tile_map(pm, np.concatenate([seg_xy, border[0]]),
                     np.concatenate([seg_known, border[1]]), box)
    digests = {name: side.digest(assigned[name]) for name, side in sides.items()}
    if tile is None:
        return TileCut(None, np.empty((0, 2), np.int64), digests)
    if check:
        try:
            tile.check()
        except ValueError as e:
            raise CutError(f"the cut of tile box {box} is not a valid planar map ({e}): use "
                           "another tile size (--tile-size or --zoom)") from None
    pkeys, tkeys = point_keys(P), point_keys(tile.points)
    cuts = tile.points[~np.isin(tkeys, pkeys)]
    return TileCut(tile, cuts, digests, border[0][_are_segments(tile, border[0])])


def _are_segments(pm: PlanarMap, rows: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Which ``x0, y0, x1, y1`` rows are segments of `pm` (either way round)."""
    keys = point_keys(pm.points)
    order = np.argsort(keys)
    ends = point_keys(rows.reshape(-1, 2))
    pos = np.minimum(np.searchsorted(keys[order], ends), max(len(keys) - 1, 0))
    found = (keys[order][pos] == ends).reshape(-1, 2).all(axis=1) if len(keys) else \
        np.zeros(len(rows), dtype=bool)
    idx = order[pos].reshape(-1, 2)
    return found & keys_in(edge_keys(idx), unique_keys(edge_keys(pm.segments)))


def _outside_is_empty(seg_xy: NDArray[np.int64], known: NDArray[np.int64], box):
    """Map segments along the box's sides have the tile's outside, no feature, beyond them."""
    x0, y0, x1, y1 = box
    known = known.copy()
    for axis, line, inward in ((0, x0, 1), (0, x1, -1), (1, y0, 1), (1, y1, -1)):
        on = (seg_xy[:, axis] == line) & (seg_xy[:, 2 + axis] == line)
        d = seg_xy[on, 3 - axis] - seg_xy[on, 1 - axis]  # along the line
        # The inside is on the left of the direction when it turns counter-clockwise to it.
        left_inside = (d * inward > 0) if axis == 1 else (d * inward < 0)
        rows = np.flatnonzero(on)
        known[rows[left_inside], 1] = -1
        known[rows[~left_inside], 0] = -1
    return seg_xy, known


def _border_segments(sides, assigned, box):
    """The box's sides split at every node on them, minus the stretches map segments cover:
    (segments as x0, y0, x1, y1 rows; known features left/right, -2 for the unknown inside)."""
    x0, y0, x1, y1 = box
    rows, known = [], []
    for name, (axis, end, inner) in SIDES.items():
        side = sides[name]
        line = (x0, x1)[end] if axis == 0 else (y0, y1)[end]
        stops = sorted({v for a, b in side.blocked for v in (a, b)} | set(assigned[name].values()))
        covered = [(a, b) for a, b in side.blocked if a < b]
        for a, b in zip(stops[:-1], stops[1:]):
            if any(c <= a and b <= d for c, d in covered):
                continue
            rows.append([line, a, line, b] if axis == 0 else [a, line, b, line])
            known.append([-2, -1] if inner == 0 else [-1, -2])
    return (np.asarray(rows, dtype=np.int64).reshape(-1, 4),
            np.asarray(known, dtype=np.int64).reshape(-1, 2))


def _tile_map(pm: PlanarMap, seg_xy: NDArray[np.int64], known: NDArray[np.int64], box):
    """The tile's PlanarMap from its segments (as coordinates) and the features known on
    their sides (-2: the tile's inside, found from the faces)."""
    ends = seg_xy.reshape(-1, 2)
    # Sorted distinct points by their int64 keys (np.unique(axis=0) sorts rows, 10x slower).
    keys, first, inv = np.unique(point_keys(ends), return_index=True, return_inverse=True)
    points = ends[first]
    seg = inv.reshape(-1, 2)
    flip = seg[:, 0] > seg[:, 1]
    seg = np.where(flip[:, None], seg[:, ::-1], seg)
    known = np.where(flip[:, None], known[:, ::-1], known)
    order = np.lexsort((seg[:, 1], seg[:, 0]))
    seg, known = seg[order], known[order]
    area2, side = _faces(points, seg, box)
    face_feature = np.full(len(area2), -3, dtype=np.int64)
    fs = np.concatenate([side[:, col] for col in (0, 1)])
    vs = np.concatenate([known[:, col] for col in (0, 1)])
    outside = (fs < 0) & (vs >= 0)
    if outside.any():
        raise CutError(f"tile box {box}: a cut piece of feature {int(vs[outside][0])} falls "
                       "outside the tile: use another tile size (--tile-size or --zoom)")
    ok = (fs >= 0) & (vs != -2)
    fs, vs = fs[ok], vs[ok]
    order = np.lexsort((vs, fs))
    fs, vs = fs[order], vs[order]
    first = np.ones(len(fs), dtype=bool)
    first[1:] = fs[1:] != fs[:-1]
    face_feature[fs[first]] = vs[first]
    clash = np.flatnonzero(face_feature[fs] != vs)
    if len(clash):
        f = fs[clash[0]]
        raise CutError(f"tile box {box}: rounding the cut nodes would change the map's topology"
                       f" (one face between features {int(face_feature[f])} and "
                       f"{int(vs[clash[0]])}): use another tile size (--tile-size or --zoom)")
    if (face_feature == -3).any():
        # Only the whole box can be bounded by its sides alone: its feature is the face of
        # the map that contains it.
        centre = shapely.points((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
        polys = pm.face_polygons()
        hit = np.flatnonzero(shapely.contains(polys, centre)) if len(polys) else []
        face_feature[face_feature == -3] = int(pm.face_feature[hit[0]]) if len(hit) else -1
    sf = np.where(side >= 0, face_feature[np.maximum(side, 0)], -1)
    is_map = sf[:, 0] != sf[:, 1]
    if not is_map.any():
        return None
    kept = seg[is_map]
    used = np.zeros(len(points), dtype=bool)
    used[kept.ravel()] = True
    remap = np.cumsum(used) - 1
    area2, side = _merged_faces(area2, side, is_map)
    points, seg, sf = points[used], remap[kept], sf[is_map]
    face_feature = np.full(len(area2), -1, dtype=np.int64)
    for col in (0, 1):
        has = side[:, col] >= 0
        face_feature[side[has, col]] = sf[has, col]
    present = np.unique(face_feature[face_feature >= 0])
    renum = np.full(pm.n_features + 1, -1, dtype=np.int64)
    renum[present] = np.arange(len(present))
    feats = _subset(pm.features, present)
    return PlanarMap(grid=pm.grid, points=points.astype(np.int64), segments=seg,
                     segment_faces=renum[sf].astype(np.int32),
                     segment_face_ids=side.astype(np.int32),
                     face_feature=renum[face_feature].astype(np.int32),
                     face_area=area2 / 2.0, features=feats)


def _merged_faces(area2: NDArray[np.int64], side: NDArray[np.int32], keep: NDArray[np.bool_]
                  ) -> tuple[NDArray[np.int64], NDArray[np.int32]]:
    """`face_sides` once the segments not in `keep` are gone: the faces on both sides of a
    segment taken out become one (with the unbounded face, unbounded), areas added up; the
    sides of the segments kept, renumbered.  (Taking an edge out of a planar graph merges
    the faces beside it; no triangulation is needed again.)"""
    n = len(area2)  # node n stands for the unbounded face
    parent = np.arange(n + 1)

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = int(parent[v])
        return v

    gone = side[~keep]
    for a, b in np.where(gone < 0, n, gone).tolist():
        ra, rb = root(a), root(b)
        if ra != rb:  # the larger root joins the smaller, and n (unbounded) is the largest
            parent[min(ra, rb)] = max(ra, rb) if n in (ra, rb) else min(ra, rb)
            parent[max(ra, rb)] = max(ra, rb) if n in (ra, rb) else min(ra, rb)
    roots = np.array([root(v) for v in range(n + 1)])
    bounded = roots[:n] != n
    label = np.full(n + 1, -1, dtype=np.int64)
    top = np.unique(roots[:n][bounded])
    label[top] = np.arange(len(top))
    face = label[roots]
    merged = np.zeros(len(top), dtype=np.int64)
    np.add.at(merged, face[:n][bounded], area2[bounded])
    s = side[keep]
    s = np.where(s >= 0, face[np.maximum(s, 0)], -1).astype(np.int32)
    s[s[:, 0] == s[:, 1]] = -1  # now one face on both sides, as face_sides gives it
    return merged, s


def _faces(points: NDArray[np.int64], seg: NDArray[np.int64], box):
    """`face_sides` of the tile's segments; crossing segments are a cut that went wrong."""
    try:
        return face_sides(points, seg)
    except ValueError as e:
        raise CutError(f"tile box {box}: rounding the cut nodes would make segments cross "
                       f"({e}): use another tile size (--tile-size or --zoom)") from None


def _subset(f: Features, rows: NDArray[np.int64]) -> Features:
    return Features(ids=f.ids[rows], columns={k: v[rows] for k, v in f.columns.items()},
                    id_field=f.id_field, id_source=f.id_source, rows=f.rows[rows],
                    input_polygons=f.input_polygons[rows], source=f.source, layer=f.layer)
