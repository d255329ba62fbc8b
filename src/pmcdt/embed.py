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
from .geometry import edge_keys, keys_in, triangle_edges, unique_keys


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
    """Feature of every triangle from the directed map edges and their (left, right) features."""
    n = len(points)
    tri = np.ascontiguousarray(triangles, dtype=np.int32)
    edges = triangle_edges(tri, n)
    marked = keys_in(edge_keys(edges), unique_keys(edge_keys(pairs))).astype(np.uint8)
    region, n_regions = _core.label_regions(tri, edges, marked, n)

    # Directed half-edges of the triangles: triangle t lies left of (a -> b).
    a = tri.reshape(-1).astype(np.int64)
    b = tri[:, [1, 2, 0]].reshape(-1).astype(np.int64)
    t_of = np.repeat(np.arange(len(tri)), 3)
    fwd = (pairs[:, 0] << 32) | pairs[:, 1]
    bwd = (pairs[:, 1] << 32) | pairs[:, 0]
    keys = np.concatenate([fwd, bwd])
    side = np.concatenate([pair_faces[:, 0], pair_faces[:, 1]])  # left of fwd, left of bwd
    order = np.argsort(keys)
    hk = (a << 32) | b
    pos = np.clip(np.searchsorted(keys[order], hk), 0, len(keys) - 1)
    hit = keys[order][pos] == hk
    feat_of_he = side[order][pos][hit]
    reg_of_he = region[t_of[hit]]

    rfeat = np.full(n_regions, -2, dtype=np.int64)
    rfeat[reg_of_he] = feat_of_he
    bad = np.flatnonzero(rfeat[reg_of_he] != feat_of_he)
    if len(bad):
        r = int(reg_of_he[bad[0]])
        raise ValueError(f"inconsistent planar map: one face is bounded by edges that give it "
                         f"features {int(rfeat[r])} and {int(feat_of_he[bad[0]])}")
    rfeat[rfeat == -2] = -1  # a region touching no map edge lies outside every feature
    return rfeat[region]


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
