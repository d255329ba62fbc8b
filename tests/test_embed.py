"""`embed.triangle_features`: the feature of every triangle from the directed map edges, checked
against triangle labels it must give back exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmcdt import delaunay
from pmcdt.embed import triangle_features


def _labelled_edges(tri: np.ndarray, label: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every directed edge between triangles of different labels and every hull edge, with the
    label on its left and on its right (-1 beyond the hull)."""
    a, b = tri.reshape(-1), tri[:, [1, 2, 0]].reshape(-1)
    owner = np.repeat(np.arange(len(tri)), 3)
    twin = {(int(u), int(v)): int(t) for u, v, t in zip(a, b, owner)}
    pairs, faces = [], []
    for u, v, t in zip(a.tolist(), b.tolist(), owner.tolist()):
        o = twin.get((v, u))
        right = -1 if o is None else int(label[o])
        if right != label[t] and (o is None or u < v):
            pairs.append((u, v))
            faces.append((int(label[t]), right))
    return np.array(pairs, np.int64).reshape(-1, 2), np.array(faces, np.int64).reshape(-1, 2)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 60), st.integers(1, 4))
def test_triangle_features_gives_back_any_labelling(seed, n, k):
    """Labels put on the triangles at random come back exactly from the edges between them
    (a region of one label may be several triangles, or a triangle alone), whichever way the
    pairs are listed."""
    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, 40, size=(n, 2)), axis=0)
    tri = delaunay(pts)
    if len(tri) == 0:
        return
    label = rng.integers(0, k, size=len(tri))
    pairs, faces = _labelled_edges(tri, label)
    flip = rng.random(len(pairs)) < 0.5  # the same edge walked the other way: sides swap
    pairs[flip] = pairs[flip, ::-1]
    faces[flip] = faces[flip, ::-1]
    got = triangle_features(pts, tri, pairs, faces)
    assert got.dtype == np.int64 and np.array_equal(got, label)


def test_triangle_features_outside_every_edge_and_unknown_pairs():
    """A region that no map edge bounds lies outside every feature (-1); a pair that is no
    edge of the triangulation gives nothing."""
    pts = np.array([[0, 0], [4, 0], [4, 4], [0, 4]])
    tri = delaunay(pts)
    assert triangle_features(pts, tri, np.empty((0, 2), np.int64),
                             np.empty((0, 2), np.int64)).tolist() == [-1, -1]
    diag = [[0, 2]] if {0, 2} <= set(tri[0]) & set(tri[1]) else [[1, 3]]
    got = triangle_features(pts, tri, np.array(diag + [[0, 0]]), np.array([[5, 7], [1, 1]]))
    assert sorted(got.tolist()) == [5, 7]


def test_triangle_features_names_both_features_of_an_inconsistent_face():
    """Two edges giving one face two features: an error naming both."""
    pts = np.array([[0, 0], [4, 0], [4, 4], [0, 4]])
    tri = delaunay(pts)
    hull = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    faces = np.array([[3, -1], [3, -1], [3, -1], [4, -1]])
    with pytest.raises(ValueError, match="inconsistent planar map: .* features 3 and 4"):
        triangle_features(pts, tri, hull, faces)
