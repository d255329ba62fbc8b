"""The former GEOS planar-map build, kept as a reference for the compiled one.

GEOS noding (exact when every crossing is a grid point, else snap rounding by
``union_all(grid_size=1)``), ``polygonize_full`` for the faces, point-in-polygon
(area majority for thin faces) for the features covering each face, the
overlap rule, dissolve and polygonize again.  Slow, independent of
``pmcdt._core``: :func:`reference_build` takes a map's quantized input polygons
and returns what the build must produce from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

SLIVER_RATIO = 0.25
SAFE_DISTANCE = 1.0


def segments_of_lines(lines) -> NDArray[np.float64]:
    """The ``(S, 2, 2)`` segments of linear geometries (consecutive vertex pairs)."""
    parts = shapely.get_parts(np.atleast_1d(lines))
    parts = parts[~shapely.is_empty(parts)]
    if not len(parts):
        return np.empty((0, 2, 2))
    c, idx = shapely.get_coordinates(parts, return_index=True)
    same = idx[1:] == idx[:-1]
    return np.stack([c[:-1][same], c[1:][same]], axis=1)


def index_segments(seg):
    """Distinct points (sorted by x, y) and distinct segments ``a < b`` (sorted)."""
    s = np.rint(seg).astype(np.int64)
    if not len(s):
        return np.empty((0, 2), np.int64), np.empty((0, 2), np.int64)
    pts, inv = np.unique(s.reshape(-1, 2), axis=0, return_inverse=True)
    e = inv.reshape(-1, 2)
    e = e[e[:, 0] != e[:, 1]]
    e = np.unique(np.sort(e, axis=1), axis=0)
    used = np.zeros(len(pts), dtype=bool)
    used[e.ravel()] = True
    remap = np.cumsum(used) - 1
    return pts[used].astype(np.int64), remap[e].astype(np.int64)


def node_polygons(polys):
    """GEOS noding: exact if every output vertex is an integer, else snap rounding."""
    lines = shapely.boundary(polys[~shapely.is_empty(polys)])
    try:
        seg = segments_of_lines(shapely.union_all(lines))
        if np.array_equal(seg, np.rint(seg)):
            return (*index_segments(seg), "exact")
    except shapely.errors.GEOSException:
        pass
    noded = shapely.union_all(lines, grid_size=1.0)
    return (*index_segments(segments_of_lines(noded)), "snap rounding")


def polygonize_segments(points, segments):
    """Bounded faces of a noded graph and the face left and right of each segment."""
    S = len(segments)
    side = np.full((S, 2), -1, dtype=np.int32)
    if S == 0:
        return np.empty(0, dtype=object), side
    lines = shapely.linestrings(points[segments].astype(np.float64))
    polys, _cuts, _dangles, invalid = shapely.polygonize_full(lines)
    assert shapely.is_empty(invalid), "the graph is not noded"
    faces = shapely.orient_polygons(shapely.get_parts(polys), exterior_cw=False)
    rings, ring_face = shapely.get_rings(faces, return_index=True)
    c, ring_idx = shapely.get_coordinates(rings, return_index=True)
    same = ring_idx[1:] == ring_idx[:-1]
    key = {tuple(p): i for i, p in enumerate(points.tolist())}
    ci = np.array([key[(int(x), int(y))] for x, y in np.rint(c).tolist()], dtype=np.int64)
    a, b = ci[:-1][same], ci[1:][same]
    fa = ring_face[ring_idx[:-1][same]]
    seg_index = {(int(u), int(v)): s for s, (u, v) in enumerate(segments.tolist())}
    for u, v, f in zip(a.tolist(), b.tolist(), fa.tolist(), strict=True):
        s = seg_index[(min(u, v), max(u, v))]
        side[s, 0 if u < v else 1] = f
    return faces, side


def coverage(faces, polys):
    """Pairs (face, feature) such that the feature covers the face."""
    if not len(faces) or not len(polys):
        return np.empty(0, np.int64), np.empty(0, np.int64)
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
    order = np.lexsort((gi, fi))
    return fi[order].astype(np.int64), gi[order].astype(np.int64)


def resolve(n_faces, face_idx, feat_idx, rule, feature_area):
    """The feature each face goes to (-1: none) under an overlap rule."""
    out = np.full(n_faces, -1, dtype=np.int32)
    if not len(face_idx):
        return out
    key = {"first": feat_idx.astype(float), "error": feat_idx.astype(float),
           "last": -feat_idx.astype(float), "largest": -feature_area[feat_idx],
           "smallest": feature_area[feat_idx]}[rule]
    order = np.lexsort((feat_idx, key, face_idx))
    f = face_idx[order]
    first = np.r_[True, f[1:] != f[:-1]]
    out[f[first]] = feat_idx[order][first]
    return out


def _sliver(faces):
    a, p = shapely.area(faces), shapely.length(faces)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, 4 * math.pi * a / (p * p), 1.0) < SLIVER_RATIO


@dataclass
class Reference:
    """What the old build made of a set of quantized polygons."""

    method: str
    noded_vertices: int
    noded_segments: int
    feature_polygons: list  # per feature, after the rule (empty polygon: no area)
    overlaps: list          # (area, covering features, winner, sliver), sorted
    gaps: list              # (area, neighbour features, sliver), sorted


def reference_build(q, rule: str = "first") -> Reference:
    """The old GEOS build of quantized polygons ``q`` (grid coordinates)."""
    feature_area = shapely.area(q)
    points, segments, method = node_polygons(q)
    faces, side = polygonize_segments(points, segments)
    fi, gi = coverage(faces, q)
    fine = resolve(len(faces), fi, gi, rule, feature_area)
    n_cov = np.bincount(fi, minlength=len(faces))
    area, sl = shapely.area(faces), _sliver(faces)
    overlaps = sorted((float(area[f]), tuple(gi[fi == f].tolist()), int(fine[f]), bool(sl[f]))
                      for f in np.flatnonzero(n_cov > 1))
    sf = np.where(side >= 0, fine[np.maximum(side, 0)], -1)
    is_map = sf[:, 0] != sf[:, 1]
    faces2, side2 = polygonize_segments(points, segments[is_map])
    feat2 = np.full(len(faces2), -2)
    seg_f = sf[is_map]
    for col in (0, 1):
        has = side2[:, col] >= 0
        feat2[side2[has, col]] = seg_f[has, col]
    polys = []
    for k in range(len(q)):
        parts = list(faces2[feat2 == k])
        polys.append(shapely.union_all(parts) if parts else shapely.Polygon())
    area2, sl2 = shapely.area(faces2), _sliver(faces2)
    gaps = []
    for f in np.flatnonzero(feat2 == -1):
        nb = set()
        for col, other in ((0, 1), (1, 0)):
            nb.update(int(x) for x in seg_f[side2[:, col] == f, other] if x >= 0)
        gaps.append((float(area2[f]), tuple(sorted(nb)), bool(sl2[f])))
    return Reference(method, len(points), len(segments), polys, overlaps, sorted(gaps))
