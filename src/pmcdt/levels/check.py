"""Checks of a level against the exact map: validity, nesting, Hausdorff distance per feature."""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from ..geometry import point_keys
from ..planarmap.model import PlanarMap
from .hierarchy import Level


def exact_faces(pm: PlanarMap) -> NDArray[np.object_]:
    """The exact map's faces as polygons, indexed by the map's own face ids."""
    return pm.face_polygons()


def shown_shapes(level: Level, faces: NDArray[np.object_]) -> NDArray[np.object_]:
    """Each of the level's features as the exact faces it shows, unioned (grid coordinates)."""
    out = np.empty(len(level.feature_index), dtype=object)
    pos = {int(f): k for k, f in enumerate(level.feature_index)}
    groups: dict[int, list] = {}
    for f, x in enumerate(level.face_shown_as.tolist()):
        if x >= 0:
            groups.setdefault(pos[x], []).append(faces[f])
    for k, parts in groups.items():
        out[k] = shapely.union_all(parts)
    return out


def hausdorff_errors(level: Level, exact: PlanarMap,
                     faces: NDArray[np.object_] | None = None) -> NDArray[np.float64]:
    """Per feature of the level, shapely's Hausdorff distance to the shape it shows exactly."""
    faces = exact_faces(exact) if faces is None else faces
    return shapely.hausdorff_distance(level.map.feature_polygons(), shown_shapes(level, faces))


def far_vertices(level: Level, exact: PlanarMap) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Exact boundary vertices farther than the tolerance from the level's boundary.

    For every feature X shown at the level and every vertex of X's boundary in
    the exact map with the level's merges applied, the distance to X's
    boundary at the level must be at most the tolerance (the discrete
    Hausdorff distance from the exact side; the level's vertices are exact
    vertices of the same boundaries, checked by `check_level`).  An R-tree of
    the level's segments makes this O(n log n), unlike `hausdorff_errors`.

    Returns
    -------
    vertex, feature : ndarrays of int64
        The offending exact vertex indices and exact feature indices.
    """
    shown = level.face_shown_as
    sid = exact.segment_face_ids
    side = np.where(sid >= 0, shown[np.maximum(sid, 0)], -1)
    kept = side[:, 0] != side[:, 1]
    S, side = exact.segments[kept], side[kept]
    v = np.concatenate([S[:, 0], S[:, 0], S[:, 1], S[:, 1]])
    f = np.concatenate([side[:, 0], side[:, 1], side[:, 0], side[:, 1]])
    nf = np.int64(exact.n_features)
    key = np.unique(v[f >= 0] * nf + f[f >= 0])
    pairs = np.stack([key // nf, key % nf], axis=1)
    m = level.map
    lside = np.where(m.segment_faces >= 0, level.feature_index[np.maximum(m.segment_faces, 0)],
                     -1)
    lines = shapely.linestrings(m.points[m.segments].astype(np.float64))
    pts = shapely.points(exact.points[pairs[:, 0]].astype(np.float64))
    tol = level.tolerance * (1 + 1e-9) + 1e-9
    i, j = shapely.STRtree(lines).query(pts, predicate="dwithin", distance=tol)
    ok = (lside[j, 0] == pairs[i, 1]) | (lside[j, 1] == pairs[i, 1])
    near = np.zeros(len(pairs), dtype=bool)
    near[i[ok]] = True
    return pairs[~near, 0], pairs[~near, 1]


def check_level(level: Level, exact: PlanarMap, faces: NDArray[np.object_] | None = None,
                hausdorff: bool = False) -> None:
    """Validate one level exactly and bound its features' distances to their exact shapes.

    Parameters
    ----------
    level : Level
    exact : PlanarMap
        The map the hierarchy was built from.
    faces : ndarray, optional
        `exact_faces(exact)`, when already at hand.
    hausdorff : bool
        Also measure `hausdorff_errors` (shapely, quadratic in a feature's
        vertices: for small maps and tests).

    Raises
    ------
    ValueError
        Naming the level's tolerance and the first offending feature or vertex.
    """
    what = f"level of tolerance {level.tolerance:g}"
    try:
        level.map.check()
    except ValueError as e:
        raise ValueError(f"{what}: invalid planar map: {e}") from None
    P, Q = exact.points, level.map.points
    kp, kq = point_keys(P), point_keys(Q)
    pos = np.clip(np.searchsorted(kp, kq), 0, len(kp) - 1)
    bad = np.flatnonzero(kp[pos] != kq)
    if len(bad):
        raise ValueError(f"{what}: vertex {Q[bad[0]].tolist()} is not a vertex of the exact map")
    ids = exact.features.ids[level.feature_index]
    if not all(i == j for i, j in zip(ids, level.map.features.ids, strict=True)):
        raise ValueError(f"{what}: feature ids differ from the exact map's")
    fv, ff = far_vertices(level, exact)
    if len(fv):
        raise ValueError(f"{what}: vertex {P[fv[0]].tolist()} of feature"
                         f" {exact.features.ids[ff[0]]!r} is farther than the tolerance from"
                         f" the feature's boundary ({len(fv)} such vertices)")
    if hausdorff:
        err = hausdorff_errors(level, exact, faces)
        over = np.flatnonzero(err > level.tolerance * (1 + 1e-9) + 1e-9)
        if len(over):
            k = over[np.argmax(err[over])]
            raise ValueError(f"{what}: feature {level.map.features.ids[k]!r} is {err[k]:.6g}"
                             f" cells from its exact shape")
