"""The compiled planar-map build: rings in, noded map with faces and features out.

The work is done in ``pmcdt._core.planar_build`` (docs/planar-build.md):
noding on the grid (exact splitting when every crossing is a grid point, else
snap rounding with hot pixels), faces by flood fill over the constrained
Delaunay triangulation of the noded segments, the features covering each face
from winding numbers, the overlap rule, and dissolve.  This module converts
shapely polygons to rings and back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from .. import _core
from .model import GRID_LIMIT, PackedPolygons

#: Overlap rules: who gets a region covered by several features.
RULES = {
    "first": "the feature that comes first in the source (lowest index) wins",
    "last": "the feature that comes last in the source wins (painter's order)",
    "largest": "the feature with the largest total area wins (ties: first)",
    "smallest": "the feature with the smallest total area wins (ties: first)",
    # (with every rule but "error", a feature left with no area at all wins what it covers)
    "error": "any overlap raises ValueError",
}
#: Isoperimetric ratio ``4 pi A / P^2`` under which a gap or overlap counts as a sliver.
SLIVER_RATIO = 0.25


@dataclass
class Arrangement:
    """The noded arrangement of a map's polygons and the map dissolved from it.

    *Fine* faces are those of every noded ring segment; the map keeps the
    segments with different features on their two sides.  Areas are in grid
    cells, perimeters in grid units; feature and face indices are -1 for none
    (a gap, or the unbounded outside).
    """

    method: str
    noded_vertices: int
    noded_segments: int
    dissolved: int
    fine_area: NDArray[np.float64]
    fine_perimeter: NDArray[np.float64]
    cover_off: NDArray[np.int64]
    cover_feature: NDArray[np.int32]
    fine_winner: NDArray[np.int32]
    points: NDArray[np.int64]
    segments: NDArray[np.int32]
    segment_features: NDArray[np.int32]
    segment_faces: NDArray[np.int32]
    face_feature: NDArray[np.int32]
    face_area: NDArray[np.float64]
    face_perimeter: NDArray[np.float64]

    @property
    def n_cover(self) -> NDArray[np.int64]:
        """Number of features covering each fine face."""
        return np.diff(self.cover_off)


def rings_of(polys: NDArray[np.object_] | PackedPolygons):
    """Rings of polygons with integer grid vertices, as the compiled build takes them.

    Returns
    -------
    xy : (M, 2) int32, ring_offsets : (R + 1,) int64, ring_feature : (R,) int32,
    ring_hole : (R,) uint8
    """
    # One WKB record per feature, walked in the core: no geometry object per part or ring.
    try:
        packed = polys if isinstance(polys, PackedPolygons) else PackedPolygons(polys)
    except ValueError:
        raise ValueError("expected polygons, got a missing geometry") from None
    try:
        return _core.wkb_rings(packed.buffer, packed.offsets, float(GRID_LIMIT))
    except ValueError as e:
        raise ValueError(f"rings_of: {e}") from None


def arrange(polys: NDArray[np.object_] | PackedPolygons, rule: str,
            feature_area: NDArray[np.float64] | None = None, snap: bool = False,
            enclaves: bool = False) -> Arrangement:
    """Build the planar map of valid polygons with integer grid vertices.

    Parameters
    ----------
    polys : ndarray of shapely (Multi)Polygons, or PackedPolygons (2D)
        One per feature, in grid coordinates.  Packed, they are unpacked only should
        thin snap-rounded faces need the polygons (`_settle_thin_faces`).
    rule : str
        One of `RULES`.
    feature_area : ndarray, optional
        Per feature, for the largest / smallest rules (default: their areas).
    snap : bool
        Snap-round even when every crossing is a grid point (the tiles of a map whose
        noding needed snap rounding somewhere are noded alike).
    enclaves : bool
        A feature that the rule leaves with no area at all (entirely covered by
        others: an enclave drawn on top) wins the regions it covers instead
        (among several such features, by the rule).

    Examples
    --------
    >>> import shapely, numpy as np
    >>> a = arrange(np.array([shapely.box(0, 0, 2, 2), shapely.box(1, 0, 3, 2)]), "first")
    >>> a.face_feature.tolist(), a.face_area.tolist(), a.cover_feature.tolist()
    ([0, 1], [4.0, 2.0], [0, 0, 1, 1])
    """
    if rule not in RULES:
        raise ValueError(f"unknown overlap_rule {rule!r}; choose one of {sorted(RULES)}")
    if feature_area is None:
        feature_area = shapely.area(polys)
    rings = rings_of(polys)
    boxes = _feature_boxes(*rings, len(polys)) if isinstance(polys, PackedPolygons) else None
    h = _core.planar_arrangement(*rings, len(polys), snap)
    del rings
    fine = h.fine()
    cover_off, cover_feature = fine["cover_off"], fine["cover_feature"]
    # A face with more area than perimeter (in cells) has a point farther than one cell from
    # its border, where the rounded rings' winding numbers are the input's: only thinner ones
    # next to a moved edge need settling.
    thin = fine["suspect"].astype(bool) & (fine["area2"] <= 2 * fine["perimeter"])
    if h.snapped and thin.any():
        cover_off, cover_feature = _settle_thin_faces(h, polys, fine, thin, boxes)
    n_fine = len(fine["area2"])
    face_idx = np.repeat(np.arange(n_fine), np.diff(cover_off))
    feat_idx = cover_feature.astype(np.int64)
    feature_area = np.asarray(feature_area, dtype=np.float64)
    winner = resolve(n_fine, face_idx, feat_idx, rule, feature_area)
    if enclaves:
        winner = _enclaves_win(winner, face_idx, feat_idx, rule, feature_area, len(polys))
    r = h.dissolve(winner)
    return Arrangement(
        method="snap rounding" if h.snapped else "exact",
        noded_vertices=int(h.noded_vertices), noded_segments=int(h.noded_segments),
        dissolved=int(r["dissolved"]), fine_area=fine["area2"] / 2.0,
        fine_perimeter=fine["perimeter"], cover_off=cover_off,
        cover_feature=cover_feature, fine_winner=winner,
        points=r["points"].astype(np.int64), segments=r["segments"].astype(np.int32),
        segment_features=r["segment_features"], segment_faces=r["segment_faces"],
        face_feature=r["face_feature"], face_area=r["face_area2"] / 2.0,
        face_perimeter=r["face_perimeter"])


def _enclaves_win(winner, face_idx, feat_idx, rule, feature_area, n_features):
    """Give the features that won no face the faces they cover."""
    won = np.zeros(n_features, dtype=bool)
    won[winner[winner >= 0]] = True
    lost = ~won[feat_idx]
    if not lost.any():
        return winner
    enclave = resolve(len(winner), face_idx[lost], feat_idx[lost], rule, feature_area)
    out = np.where(enclave >= 0, enclave, winner).astype(np.int32)
    # Never at the cost of the surrounding feature's whole area (a duplicate is no enclave).
    still = np.zeros(n_features + 1, dtype=bool)
    still[out] = True  # out == -1 marks the last slot, never a feature
    revert = (enclave >= 0) & (winner >= 0) & ~still[np.maximum(winner, 0)]
    out[revert] = winner[revert]
    return out


#: Distance (grid cells) from the face boundary beyond which a point test is conclusive.
SAFE_DISTANCE = 1.0


def _feature_boxes(xy, off, feature, _hole, n: int) -> NDArray[np.float64]:
    """``(xmin, ymin, xmax, ymax)`` of each feature's rings (NaN for a feature without)."""
    out = np.full((n, 4), np.nan)
    keep = np.flatnonzero(np.diff(off) > 0)
    if not len(keep):
        return out
    lo = np.minimum.reduceat(xy, off[keep], axis=0) if len(xy) else np.empty((0, 2))
    hi = np.maximum.reduceat(xy, off[keep], axis=0) if len(xy) else np.empty((0, 2))
    f = feature[keep]  # rings come feature by feature
    first = np.flatnonzero(np.r_[True, f[1:] != f[:-1]])
    out[f[first], :2] = np.minimum.reduceat(lo, first, axis=0)
    out[f[first], 2:] = np.maximum.reduceat(hi, first, axis=0)
    return out


def _candidates(polys, boxes, faces) -> tuple[NDArray[np.object_], NDArray[np.int64]]:
    """The polygons (unpacked) whose boxes meet a face's box, and their feature indices: any
    that contains a point of a face or meets it is among them."""
    if boxes is None:
        return np.asarray(polys), np.arange(len(polys))
    has = np.flatnonzero(~np.isnan(boxes[:, 0]))
    tree = shapely.STRtree(shapely.box(*shapely.bounds(faces).T))
    hit, _ = tree.query(shapely.box(*boxes[has].T), predicate="intersects")
    cand = has[np.unique(hit)]
    return np.asarray(polys[cand]), cand


def _settle_thin_faces(h, polys, fine, thin, boxes=None):
    """Features covering the fine faces next to edges that snap rounding moved, decided
    against the polygons before rounding: by a point farther than one cell from the face's
    border (rounding moves borders by less), or else by the larger part of the face's area.

    Between two borders digitized almost on top of each other, snap rounding routes each
    feature's copy through different grid points; the winding numbers of the rounded rings
    would then leave the thin face between them to neither (or both) features, where the
    input gives it to the one covering most of it.
    """
    pts, edges, ids = h.noded()
    sus = np.flatnonzero(thin)
    # Rings of the thin faces only: every other face becomes the outside of the walk.
    rank = np.full(len(thin) + 1, -1, dtype=np.int32)
    rank[sus] = np.arange(len(sus), dtype=np.int32)
    ids = rank[ids]  # index -1 (the outside) reads the last slot, -1
    keep = (ids >= 0).any(axis=1)
    faces = face_polygons(pts.astype(np.int64), edges[keep], ids[keep], len(sus))
    polys, index = _candidates(polys, boxes, faces)  # index: their feature indices
    tree = shapely.STRtree(polys)
    rp = shapely.point_on_surface(faces)
    safe = shapely.distance(rp, shapely.boundary(faces)) > SAFE_DISTANCE
    fi, gi = tree.query(rp[safe], predicate="within")
    fi = np.flatnonzero(safe)[fi]
    unsafe = np.flatnonzero(~safe)
    if len(unsafe):
        uf, ug = tree.query(faces[unsafe], predicate="intersects")
        uf = unsafe[uf]
        b = shapely.bounds(faces[uf])
        clipped = np.array([shapely.clip_by_rect(polys[g], x0 - 1, y0 - 1, x1 + 1, y1 + 1)
                            for g, (x0, y0, x1, y1) in zip(ug, b, strict=True)], dtype=object)
        inter = shapely.area(shapely.intersection(faces[uf], clipped))
        major = inter > 0.5 * shapely.area(faces[uf])
        fi, gi = np.r_[fi, uf[major]], np.r_[gi, ug[major]]
    off, feat = fine["cover_off"], fine["cover_feature"]
    n = len(off) - 1
    face = np.repeat(np.arange(n), np.diff(off))
    keep = ~thin[face]
    face = np.r_[face[keep], sus[fi]]
    feat = np.r_[feat[keep], index[gi]].astype(np.int32)
    order = np.lexsort((feat, face))
    face, feat = face[order], feat[order]
    return np.r_[0, np.cumsum(np.bincount(face, minlength=n))].astype(np.int64), feat


def resolve(n_faces: int, face_idx: NDArray[np.int64], feat_idx: NDArray[np.int64],
            rule: str, feature_area: NDArray[np.float64]) -> NDArray[np.int32]:
    """The feature each face goes to (-1: none covers it) under an overlap rule.

    ``face_idx`` must be sorted.  ``rule="error"`` leaves overlapping faces to the caller
    (it raises there, with the ids); here they get their first feature.

    Examples
    --------
    >>> import numpy as np
    >>> f, g = np.array([0, 1, 1]), np.array([0, 0, 1])
    >>> resolve(3, f, g, "first", np.array([1.0, 5.0])).tolist()
    [0, 0, -1]
    >>> resolve(3, f, g, "largest", np.array([1.0, 5.0])).tolist()
    [0, 1, -1]
    """
    out = np.full(n_faces, -1, dtype=np.int32)
    if not len(face_idx):
        return out
    if rule in ("first", "error"):
        key = feat_idx.astype(np.float64)
    elif rule == "last":
        key = -feat_idx.astype(np.float64)
    elif rule == "largest":
        key = -feature_area[feat_idx]
    else:
        key = feature_area[feat_idx]
    order = np.lexsort((feat_idx, key, face_idx))
    f = face_idx[order]
    first = np.r_[True, f[1:] != f[:-1]]
    out[f[first]] = feat_idx[order][first]
    return out


def shape_stats(area: NDArray[np.float64], perimeter: NDArray[np.float64]
                ) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Per region: thin (a sliver) or not, and its estimated width ``3 A / P`` (cells)."""
    p = np.asarray(perimeter, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(p > 0, 4 * math.pi * area / (p * p), 1.0)
        width = np.where(p > 0, 3 * area / p, 0.0)
    return ratio < SLIVER_RATIO, width


def face_polygons(points: NDArray[np.int64], segments: NDArray[np.int64],
                  face_ids: NDArray[np.int32], n_faces: int) -> NDArray[np.object_]:
    """Each face of a planar map as a shapely Polygon (shell counter-clockwise, holes clockwise).

    Parameters
    ----------
    points, segments : the map's points and segments
    face_ids : (S, 2) int32
        Face left and right of each segment ``a -> b`` (-1: the outside).
    n_faces : int
    """
    if n_faces == 0:
        return np.empty(0, dtype=object)
    rv, ro, fo = _core.face_rings(np.ascontiguousarray(points, dtype=np.int32),
                                  np.ascontiguousarray(segments, dtype=np.int32),
                                  np.ascontiguousarray(face_ids, dtype=np.int32), int(n_faces))
    closed = np.insert(rv, ro[1:], rv[ro[:-1]])  # repeat each ring's first vertex at its end
    coords = points[closed].astype(np.float64)
    ring_off = ro + np.arange(len(ro))
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, coords, (ring_off, fo))
