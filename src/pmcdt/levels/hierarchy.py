"""The hierarchy of levels: valid planar maps on one grid, coarsest first, the exact map last."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..planarmap.model import Features, PlanarMap
from ..planarmap.report import Report
from .chains import Chains, find_chains
from .merge import FaceMerger
from .simplify import simplify_chains

#: The coarsest default tolerance is the map's extent over this: one pixel of a whole-map
#: thumbnail this wide, the first picture a client needs (counties-10m then fits in 10 KB).
OVERVIEW_PIXELS = 192
#: Each default tolerance is the one before over this: a level every two zoom levels (fewer,
#: larger refinements cost fewer bytes in all than one per zoom level).
LEVEL_STEP = 4
#: At most this many levels by default (the exact one included).
MAX_DEFAULT_LEVELS = 8


@dataclass
class Level:
    """One level of the hierarchy.

    Attributes
    ----------
    tolerance : float
        In grid cells: every feature of :attr:`map` is within this Hausdorff
        distance of its shape in the exact map once the level's merges are
        applied (see docs/levels.md); 0 for the exact map.
    map : PlanarMap
        A valid planar map on the exact map's grid whose vertices are a subset
        of the exact map's (and of every finer level's).
    feature_index : ndarray of int64
        For each feature of :attr:`map`, its index among the exact map's
        features (ids and attributes are those of the exact map).
    face_shown_as : ndarray of int64
        For each face of the exact map, the exact feature index whose id the
        level shows there (-1: a gap or the outside).  Faces of merged
        features show their absorber.
    """

    tolerance: float
    map: PlanarMap
    feature_index: NDArray[np.int64]
    face_shown_as: NDArray[np.int64]

    def shown_as(self, exact: PlanarMap, feature: int) -> int:
        """The exact feature shown over most of `feature`'s exact area (itself when present).

        Parameters
        ----------
        exact : PlanarMap
            The map the hierarchy was built from.
        feature : int
            An exact feature index.

        Returns
        -------
        int
            An exact feature index, or -1 when the feature's area went to a gap
            or the outside.
        """
        if feature in set(self.feature_index.tolist()):
            return int(feature)
        mine = exact.face_feature == feature
        weight = np.bincount(self.face_shown_as[mine] + 1, weights=exact.face_area[mine])
        return int(np.argmax(weight)) - 1


def default_tolerances(pm: PlanarMap, levels: int | None = None) -> list[float]:
    """Tolerances in grid cells, coarsest first, each `LEVEL_STEP` times the next.

    Parameters
    ----------
    pm : PlanarMap
    levels : int, optional
        Number of levels including the exact one (at least 1).  Default: down
        to an eighth of the median segment length (finer tolerances remove
        almost nothing) or one cell, whichever is larger, and at most
        `MAX_DEFAULT_LEVELS` levels.

    Returns
    -------
    list of float
        ``levels - 1`` tolerances, the first the map's extent over
        `OVERVIEW_PIXELS` (at least one cell).

    Examples
    --------
    >>> from pmcdt.planarmap import build_from_polygons
    >>> import shapely
    >>> pm = build_from_polygons([shapely.box(0, 0, 4096, 2048), shapely.box(4096, 0, 8192, 2048)])
    >>> default_tolerances(pm)  # long straight segments: finer levels would change nothing
    [42.666666666666664]
    >>> default_tolerances(pm, levels=4)
    [42.666666666666664, 10.666666666666666, 2.6666666666666665]
    """
    P = pm.points
    extent = float((P.max(axis=0) - P.min(axis=0)).max()) if len(P) else 0.0
    top = max(extent / OVERVIEW_PIXELS, 1.0)
    if levels is None:
        d = P[pm.segments[:, 1]] - P[pm.segments[:, 0]]
        finest = max(float(np.median(np.hypot(d[:, 0], d[:, 1]))) / 8 if len(d) else 1.0, 1.0)
        steps = math.log(max(top / finest, 1.0), LEVEL_STEP)
        levels = min(int(math.floor(steps)) + 2, MAX_DEFAULT_LEVELS)
    if levels < 1:
        raise ValueError(f"levels must be at least 1 (the exact map), got {levels}")
    return [top / float(LEVEL_STEP) ** k for k in range(levels - 1)]


def _check_tolerances(tolerances) -> list[float]:
    tol = [float(t) for t in tolerances]
    for t in tol:
        if not (math.isfinite(t) and t > 0):
            raise ValueError(f"tolerances must be positive numbers of grid cells, got {t!r}")
    if any(a <= b for a, b in zip(tol, tol[1:], strict=False)):
        raise ValueError(f"tolerances must decrease strictly, coarsest first: got {tol}")
    return tol


def build_levels(pm: PlanarMap, tolerances=None, levels: int | None = None,
                 progress: bool | None = None) -> list[Level]:
    """The hierarchy of a planar map, coarsest first; the last level is `pm` itself.

    Parameters
    ----------
    pm : PlanarMap
        A valid map (``pm.check()`` passes).
    tolerances : sequence of float, optional
        Tolerances in grid cells of the simplified levels, strictly
        decreasing (coarsest first).  Default: `default_tolerances`.
    levels : int, optional
        With no `tolerances`: the number of levels, the exact one included.
    progress : bool, optional
        A progress bar per level (default: when stderr is a terminal).

    Returns
    -------
    list of Level
        ``len(tolerances) + 1`` levels.  Level k's vertices are a subset of
        level k+1's; each level is built from the next finer one by merging
        faces whose extent is at most its tolerance into the neighbour that
        shares most of their boundary, then simplifying the chains.

    Examples
    --------
    >>> from pmcdt.planarmap import build_from_polygons
    >>> import shapely
    >>> up = shapely.Polygon([(0, 0), (50, 1), (100, 0), (100, 100), (0, 100)])
    >>> down = shapely.Polygon([(0, 0), (50, 1), (100, 0), (100, -100), (0, -100)])
    >>> levels = build_levels(build_from_polygons([up, down]), tolerances=[2.0])
    >>> [len(lv.map.points) for lv in levels]   # the shared border's bump goes, for both
    [6, 7]
    """
    if tolerances is None:
        tolerances = default_tolerances(pm, levels)
    elif levels is not None:
        raise ValueError("give tolerances or levels, not both")
    tol = _check_tolerances(tolerances)
    merger = FaceMerger(pm)
    alive = np.ones(len(pm.points), dtype=bool)
    out = [Level(0.0, pm, np.arange(pm.n_features, dtype=np.int64),
                 pm.face_feature.astype(np.int64))]
    if progress is None:
        progress = sys.stderr.isatty()
    steps = reversed(tol)
    if progress:
        from tqdm import tqdm

        steps = tqdm(list(steps), desc="levels", unit="level")
    for t in steps:
        merger.merge_small(t)
        keep = merger.kept_segments()
        on_map = np.zeros(len(pm.points), dtype=bool)
        on_map[pm.segments[keep].ravel()] = True
        alive &= on_map
        chains = find_chains(len(pm.points), pm.segments, keep, anchor_ok=alive)
        alive, slot_alive = simplify_chains(pm.points, chains, alive, t)
        level_map, index = assemble(pm, chains, slot_alive, merger, t)
        out.append(Level(t, level_map, index, merger.face_features()[:-1]))
    return out[::-1]


def assemble(pm: PlanarMap, chains: Chains, slot_alive: NDArray[np.bool_],
             merger: FaceMerger, tolerance: float) -> tuple[PlanarMap, NDArray[np.int64]]:
    """The planar map of the current vertices of `chains`, its faces those of `merger`.

    Returns the map and, per feature of it, the exact feature index.
    """
    live = np.flatnonzero(slot_alive)
    cid = np.searchsorted(chains.offsets, live, side="right") - 1
    same = cid[:-1] == cid[1:]
    a, b = chains.seq[live[:-1][same]], chains.seq[live[1:][same]]
    c = cid[:-1][same]
    # Faces left and right of every chain (union-find roots; the outside is merger.outside).
    root = np.array([merger.find(f) for f in range(merger.outside + 1)], dtype=np.int64)
    lr = root[merger.sides[chains.first_segment[c]]]
    lr = np.where(chains.forward[c][:, None], lr, lr[:, ::-1])
    flip = a > b
    a, b = np.where(flip, b, a), np.where(flip, a, b)
    lr = np.where(flip[:, None], lr[:, ::-1], lr)
    used = np.unique(np.concatenate([a, b]))
    a, b = np.searchsorted(used, a), np.searchsorted(used, b)
    order = np.lexsort((b, a))
    segments = np.stack([a[order], b[order]], axis=1).astype(np.int64)
    lr = lr[order]
    faces = np.unique(lr[lr != merger.outside])
    face_ids = np.where(lr != merger.outside, np.searchsorted(faces, lr), -1).astype(np.int32)
    face_exact_feature = np.array([merger.feature[f] for f in faces.tolist()], dtype=np.int64)
    index = np.unique(face_exact_feature[face_exact_feature >= 0])
    face_feature = np.where(face_exact_feature >= 0,
                            np.searchsorted(index, face_exact_feature), -1).astype(np.int32)
    seg_faces = np.where(face_ids >= 0, face_feature[np.maximum(face_ids, 0)], -1)
    points = pm.points[used]
    f = pm.features
    features = Features(ids=f.ids[index], columns={k: v[index] for k, v in f.columns.items()},
                        id_field=f.id_field, id_source=f.id_source, rows=f.rows[index],
                        input_polygons=f.input_polygons[index], source=f.source, layer=f.layer)
    report = Report(source=pm.report.source, layer=pm.report.layer, grid=pm.report.grid,
                    notes=[f"level of tolerance {tolerance:g} grid cells"])
    level = PlanarMap(grid=pm.grid, points=points, segments=segments,
                      segment_faces=seg_faces.astype(np.int32), segment_face_ids=face_ids,
                      face_feature=face_feature,
                      face_area=face_areas(points, segments, face_ids, len(faces)),
                      features=features, report=report)
    return level, index.astype(np.int64)


def face_areas(points: NDArray[np.int64], segments: NDArray[np.int64], face_ids: NDArray,
               n_faces: int) -> NDArray[np.float64]:
    """Area of every face in grid cells, from exact integer sums over its boundary."""
    base = points.min(axis=0)
    p, q = points[segments[:, 0]] - base, points[segments[:, 1]] - base
    cross = (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]).astype(object)  # twice the signed area
    twice = [0] * n_faces
    for col, sign in ((0, 1), (1, -1)):  # the face on the left of a -> b gains +cross
        for k, x in zip(face_ids[:, col].tolist(), cross.tolist(), strict=True):
            if k >= 0:
                twice[k] += sign * x
    return np.array([t / 2 for t in twice], dtype=np.float64)
