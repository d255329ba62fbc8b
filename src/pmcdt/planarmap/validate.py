"""Exact validation of a :class:`~pmcdt.planarmap.model.PlanarMap` (integer arithmetic).

Orientations of grid points (coordinates below 2^30) are differences below 2^31
multiplied pairwise, so every 64-bit determinant here is exact.  Floating point
is used only to *find* candidate pairs (bounding boxes of integer coordinates,
which doubles represent exactly) and to pre-sort directions, which is then
verified exactly.
"""

from __future__ import annotations

from functools import cmp_to_key

import numpy as np

from ..geometry import _name_indices as _listed
from .model import GRID_LIMIT


def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact sign-carrying orientation of (a, b, c) for int64 grid points (>0: CCW)."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - \
        (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _check_arrays(pm) -> None:
    P, S = pm.points, pm.segments
    if P.ndim != 2 or P.shape[1] != 2 or P.dtype != np.int64:
        raise ValueError(f"points: expected an (N, 2) int64 array, got {P.dtype} {P.shape}")
    bad = np.flatnonzero(((P < 0) | (P >= GRID_LIMIT)).any(axis=1))
    if len(bad):
        raise ValueError(f"points outside [0, 2**30) at rows {_listed(bad)}")
    order = np.lexsort((P[:, 1], P[:, 0]))
    if not np.array_equal(order, np.arange(len(P))):
        raise ValueError("points are not sorted by (x, y)")
    dup = np.flatnonzero((np.diff(P, axis=0) == 0).all(axis=1))
    if len(dup):
        raise ValueError(f"duplicate points at rows {_listed(dup + 1)}")
    if S.ndim != 2 or S.shape[1] != 2:
        raise ValueError(f"segments: expected an (S, 2) array, got {S.shape}")
    bad = np.flatnonzero(((S < 0) | (S >= len(P))).any(axis=1))
    if len(bad):
        raise ValueError(f"segments with invalid point indices at rows {_listed(bad)}")
    bad = np.flatnonzero(S[:, 0] >= S[:, 1])
    if len(bad):
        raise ValueError(f"segments not stored as a < b (or zero-length) at rows {_listed(bad)}")
    order = np.lexsort((S[:, 1], S[:, 0]))
    if not np.array_equal(order, np.arange(len(S))):
        raise ValueError("segments are not sorted")
    dup = np.flatnonzero((np.diff(S, axis=0) == 0).all(axis=1))
    if len(dup):
        raise ValueError(f"duplicate segments at rows {_listed(dup + 1)}")
    used = np.zeros(len(P), dtype=bool)
    used[S.ravel()] = True
    if not used.all():
        raise ValueError(f"points on no segment at rows {_listed(np.flatnonzero(~used))}")


def _check_noding(pm) -> None:
    """No crossing, overlap or point inside a segment: the core's PSLG validator (exact)."""
    from ..conforming import validate_segments

    validate_segments(pm.points, pm.segments)


def _direction_key(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    half = ~((v[:, 1] > 0) | ((v[:, 1] == 0) & (v[:, 0] > 0)))  # 0: upper half-plane
    return half.astype(np.int64), np.arctan2(v[:, 1].astype(float), v[:, 0].astype(float))


def _ccw_less(u, v) -> bool:
    hu = not (u[1] > 0 or (u[1] == 0 and u[0] > 0))
    hv = not (v[1] > 0 or (v[1] == 0 and v[0] > 0))
    if hu != hv:
        return hu < hv
    return u[0] * v[1] - u[1] * v[0] > 0


def _check_labels(pm) -> None:
    P, S = pm.points, pm.segments
    sf, sid = pm.segment_faces, pm.segment_face_ids
    F = len(pm.face_feature)
    nf = pm.n_features
    if sf.shape != S.shape or sid.shape != S.shape:
        raise ValueError("segment_faces and segment_face_ids must have the shape of segments")
    bad = np.flatnonzero(sf[:, 0] == sf[:, 1])
    if len(bad):
        raise ValueError(f"segments with the same feature on both sides at rows {_listed(bad)}")
    bad = np.flatnonzero(((sf < -1) | (sf >= nf)).any(axis=1))
    if len(bad):
        raise ValueError(f"segment_faces with invalid feature indices at rows {_listed(bad)}")
    bad = np.flatnonzero(((sid < -1) | (sid >= F)).any(axis=1))
    if len(bad):
        raise ValueError(f"segment_face_ids with invalid face indices at rows {_listed(bad)}")
    ff = pm.face_feature
    if ((ff < -1) | (ff >= nf)).any():
        raise ValueError("face_feature has invalid feature indices")
    expect = np.where(sid >= 0, ff[np.maximum(sid, 0)], -1)
    bad = np.flatnonzero((expect != sf).any(axis=1))
    if len(bad):
        raise ValueError(f"segment_faces disagree with face_feature at rows {_listed(bad)}")

    # Half-edges: h = 2s goes a -> b, 2s+1 goes b -> a; left/right face ids.
    org = np.empty(2 * len(S), dtype=np.int64)
    org[0::2], org[1::2] = S[:, 0], S[:, 1]
    dst = np.empty_like(org)
    dst[0::2], dst[1::2] = S[:, 1], S[:, 0]
    left = np.empty_like(org)
    right = np.empty_like(org)
    left[0::2], left[1::2] = sid[:, 0], sid[:, 1]
    right[0::2], right[1::2] = sid[:, 1], sid[:, 0]
    vec = P[dst] - P[org]
    half, ang = _direction_key(vec)
    order = np.lexsort((ang, half, org))
    o = org[order]
    starts = np.flatnonzero(np.r_[True, o[1:] != o[:-1]])
    ends = np.r_[starts[1:], len(o)]
    # Verify the float pre-sort exactly; re-sort a vertex's fan where it fails.
    same = o[1:] == o[:-1]
    u, w = vec[order[:-1]], vec[order[1:]]
    hu, hw = half[order[:-1]], half[order[1:]]
    cross = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    fine = (hu < hw) | ((hu == hw) & (cross > 0))
    for k in np.flatnonzero(same & ~fine):
        v = o[k]
        st = starts[np.searchsorted(starts, k, side="right") - 1]
        en = ends[np.searchsorted(starts, k, side="right") - 1]
        fan = list(order[st:en])
        fan.sort(key=cmp_to_key(lambda x, y, v=v: -1 if _ccw_less(vec[x], vec[y]) else
                                (1 if _ccw_less(vec[y], vec[x]) else 0)))
        for a_, b_ in zip(fan, fan[1:], strict=False):
            if not _ccw_less(vec[a_], vec[b_]):
                raise ValueError(f"two segments leave point {v} in the same direction")
        order[st:en] = fan
    nxt = np.empty_like(order)
    nxt[:-1] = order[1:]
    nxt[ends - 1] = order[starts]
    # The wedge from h counter-clockwise to the next h' is left of h, right of h'.
    bad = np.flatnonzero(left[order] != right[nxt])
    if len(bad):
        h = order[bad[0]]
        raise ValueError(
            f"inconsistent face labels around point {int(org[h])}"
            f" (segments {int(h // 2)} and {int(nxt[bad[0]] // 2)})")

    # Exact doubled areas from the boundary: sum of cross(p, q) over half-edges
    # with the face on the left.
    base = P.min(axis=0) if len(P) else np.zeros(2, dtype=np.int64)
    p, q = P[org] - base, P[dst] - base
    cr = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    has = left >= 0
    lf, crs = left[has], cr[has].astype(object)
    srt = np.argsort(lf, kind="stable")
    lf, crs = lf[srt], crs[srt]
    seen = np.unique(lf)
    if len(seen) != F:
        missing = np.setdiff1d(np.arange(F), seen)
        raise ValueError(f"faces with no boundary segment: {_listed(missing)}")
    idx = np.searchsorted(lf, seen)
    twice = np.add.reduceat(crs, idx) if len(crs) else np.zeros(0, dtype=object)
    for k, t in zip(seen, twice, strict=False):
        if t <= 0:
            raise ValueError(f"face {k} has non-positive area ({t} / 2)")
        if abs(2 * float(pm.face_area[k]) - float(t)) > 1e-9 * float(t):
            raise ValueError(f"face {k}: recorded area {pm.face_area[k]} but boundary gives {t}/2")
    have = np.zeros(nf, dtype=bool)
    have[ff[ff >= 0]] = True
    index = {fid: k for k, fid in enumerate(pm.features.ids)}
    for d in pm.report.emptied:  # rows kept with an empty geometry have no face
        if d.feature in index:
            have[index[d.feature]] = True
    if not have.all():
        raise ValueError(f"features with no face: {_listed(np.flatnonzero(~have))}")


def check_planar_map(pm) -> None:
    """Run every exact check on a planar map (see :meth:`PlanarMap.check`)."""
    _check_arrays(pm)
    if len(pm.segments):
        _check_noding(pm)
    _check_labels(pm)
