"""Which features cover each face, and the rule that settles overlaps.

A face of the noded arrangement lies entirely inside or outside each feature's
*noded* boundary.  Snap rounding moves a boundary by at most half a cell
diagonal (< 0.71 cells), so a face point farther than one cell from the face
boundary is inside a feature's quantized polygon exactly when the whole face
is inside its noded polygon: one point-in-polygon test decides.  Faces without
such a point (thin faces, mostly near crossings that snap rounding moved)
are decided by area: the feature covering more than half the face covers it.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

#: Overlap rules: who gets a region covered by several features.
RULES = {
    "first": "the feature that comes first in the source (lowest index) wins",
    "last": "the feature that comes last in the source wins (painter's order)",
    "largest": "the feature with the largest total area wins (ties: first)",
    "smallest": "the feature with the smallest total area wins (ties: first)",
    "error": "any overlap raises ValueError",
}
#: Distance (grid cells) from the face boundary beyond which a point test is conclusive.
SAFE_DISTANCE = 1.0


def coverage(faces: NDArray[np.object_], polys: NDArray[np.object_]
             ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs ``(face, feature)`` such that the feature covers the face.

    Returns
    -------
    face_idx, feature_idx : int64 arrays, sorted by face then feature.
    """
    if not len(faces) or not len(polys):
        return np.empty(0, np.int64), np.empty(0, np.int64)
    tree = shapely.STRtree(polys)
    rp = shapely.point_on_surface(faces)
    dist = shapely.distance(rp, shapely.boundary(faces))
    safe = dist > SAFE_DISTANCE
    fi, gi = tree.query(rp[safe], predicate="within")
    fi = np.flatnonzero(safe)[fi]
    unsafe = np.flatnonzero(~safe)
    if len(unsafe):
        uf, ug = tree.query(faces[unsafe], predicate="intersects")
        uf = unsafe[uf]
        # Clip the (possibly huge) feature to the face box before intersecting.
        b = shapely.bounds(faces[uf])
        clipped = np.array([shapely.clip_by_rect(polys[g], x0 - 1, y0 - 1, x1 + 1, y1 + 1)
                            for g, (x0, y0, x1, y1) in zip(ug, b, strict=False)], dtype=object)
        inter = shapely.area(shapely.intersection(faces[uf], clipped))
        major = inter > 0.5 * shapely.area(faces[uf])
        fi, gi = np.r_[fi, uf[major]], np.r_[gi, ug[major]]
    order = np.lexsort((gi, fi))
    return fi[order].astype(np.int64), gi[order].astype(np.int64)


def resolve(n_faces: int, face_idx: NDArray[np.int64], feat_idx: NDArray[np.int64],
            rule: str, feature_area: NDArray[np.float64]) -> NDArray[np.int32]:
    """The feature each face goes to (-1: none covers it) under an overlap rule.

    ``rule="error"`` leaves overlapping faces to the caller (it raises there,
    with the ids); here they get their first feature.

    Examples
    --------
    >>> import numpy as np
    >>> f, g = np.array([0, 1, 1]), np.array([0, 0, 1])
    >>> resolve(3, f, g, "first", np.array([1.0, 5.0])).tolist()
    [0, 0, -1]
    >>> resolve(3, f, g, "largest", np.array([1.0, 5.0])).tolist()
    [0, 1, -1]
    """
    if rule not in RULES:
        raise ValueError(f"unknown overlap_rule {rule!r}; choose one of {sorted(RULES)}")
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
