"""Embed a planar map in its conforming triangulation: the codec's input.

Every segment of the planar map is a chain of triangulation edges (or an
explicit constraint).  The feature of each triangle follows from the sides of
those chains: a chain edge walked in its segment's direction has the
segment's left feature on its left.  Triangles connected without crossing a
map edge form a region and share one feature; a region whose boundary edges
disagree means the planar map's faces are inconsistent, which is an error.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import _core
from .codec import TriangulatedMap
from .codec.attributes import FeatureTable, column_types


def chain_edges(chain_offsets: NDArray, chain_nodes: NDArray) -> tuple[NDArray, NDArray]:
    """Consecutive node pairs of every chain, and the segment each pair belongs to."""
    off = np.asarray(chain_offsets, dtype=np.int64)
    nodes = np.asarray(chain_nodes, dtype=np.int64)
    keep = np.ones(max(len(nodes) - 1, 0), dtype=bool)
    keep[off[1:-1] - 1] = False  # the pair joining one chain's end to the next chain's start
    pairs = np.stack([nodes[:-1], nodes[1:]], axis=1)[keep]
    seg = np.repeat(np.arange(len(off) - 1), np.diff(off) - 1)
    return pairs, seg


def triangle_features(points: NDArray, triangles: NDArray, pairs: NDArray, pair_faces: NDArray
                      ) -> NDArray[np.int64]:
    """Feature of every triangle from the directed map edges and their (left, right) features.

    One compiled pass (`_core.side_labels`): the triangles joined across edges that are no
    map edge form regions, and each takes the feature its bounding edges give it.
    """
    tri = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1, 3)
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    faces = np.asarray(pair_faces, dtype=np.int64).reshape(-1, 2)
    return _core.side_labels(tri, len(points), pairs, np.ascontiguousarray(faces[:, 0]),
                             np.ascontiguousarray(faces[:, 1]))


def embed(planar_map, conforming) -> TriangulatedMap:
    """The `TriangulatedMap` of a planar map and its conforming triangulation."""
    pm, cf = planar_map, conforming
    segs = np.asarray(pm.segments, dtype=np.int64)
    pairs, seg = chain_edges(cf.chain_offsets, cf.chain_nodes)
    faces = np.asarray(pm.segment_faces, dtype=np.int64)
    pair_faces = faces[seg]
    constrained = np.asarray(getattr(cf, "constrained", np.empty(0, np.int64)), dtype=np.int64)
    cons = segs[constrained] if len(constrained) else np.empty((0, 2), np.int64)
    if len(cons):
        pairs = np.concatenate([pairs, cons])
        pair_faces = np.concatenate([pair_faces, faces[constrained]])
    tri_feature = triangle_features(cf.points, cf.triangles, pairs, pair_faces)
    feats = pm.features
    return TriangulatedMap(np.asarray(cf.points, dtype=np.int64), len(pm.points), pairs,
                           np.asarray(cf.triangles, dtype=np.int32), tri_feature,
                           FeatureTable(feats.ids, dict(feats.columns)), pm.grid, cons,
                           column_types(feats.columns))
