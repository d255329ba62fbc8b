"""One convention for every triangle array and one dtype for every index array of every
result: counter-clockwise, starting at the smallest index, rows sorted; int32."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import pmcdt
from pmcdt.constrained import DelaunayMesh
from pmcdt.geometry import normalize_triangles


def check_convention(points, tri) -> None:
    """`tri` is int32, counter-clockwise, each row led by its smallest index, rows sorted."""
    assert tri.dtype == np.int32 and tri.ndim == 2 and tri.shape[1] == 3
    if not len(tri):
        return
    p = np.asarray(points, dtype=np.int64)[tri]
    twice = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    assert (twice > 0).all()
    assert ((tri[:, 0] < tri[:, 1]) & (tri[:, 0] < tri[:, 2])).all()
    rows = [tuple(r) for r in tri.tolist()]
    assert rows == sorted(rows)


points = st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40)), min_size=0, max_size=40,
                  unique=True)


@settings(max_examples=60, deadline=None)
@given(pts=points)
def test_every_triangulation_result_follows_the_convention(pts):
    p = np.asarray(pts, dtype=np.int64).reshape(-1, 2)
    tri = pmcdt.delaunay(p)
    check_convention(p, tri)
    mesh = DelaunayMesh(p)
    assert np.array_equal(mesh.triangles, tri)
    assert mesh.halfedges.dtype == np.int32
    check_convention(p, pmcdt.constrained_delaunay(p, []))
    if len(tri):
        # Any other triangulation of the points (here: each row rotated, the rows reversed)
        # comes back exactly as `delaunay`.
        assert np.array_equal(pmcdt.canonicalize(p, np.roll(tri[::-1], 1, axis=1)), tri)
        # Segments that are Delaunay edges: the conforming result in the same convention.
        hull = sorted({(int(a), int(b)) for a, b in pmcdt.delaunay_edges(p).tolist()})[:3]
        r = pmcdt.conforming_delaunay(p, hull)
        check_convention(r.points, r.triangles)
        for name in ("triangles", "chain_offsets", "chain_nodes", "steiner_segment",
                     "constrained"):
            assert getattr(r, name).dtype == np.int32, name


@settings(max_examples=60, deadline=None)
@given(pts=points, seed=st.integers(0, 2**32 - 1))
def test_normalize_triangles_relabels_into_the_convention(pts, seed):
    """After relabelling the points (as the encoder's node order does), `normalize_triangles`
    gives the triangulation of the relabelled points, and `order` maps its rows back."""
    p = np.asarray(pts, dtype=np.int64).reshape(-1, 2)
    tri = pmcdt.delaunay(p)
    perm = np.random.default_rng(seed).permutation(len(p))
    new = np.empty(len(p), dtype=np.int64)
    new[perm] = np.arange(len(p))
    relabelled = new[tri].astype(np.int32)
    r = normalize_triangles(relabelled)
    t, order = r.triangles, r.order
    assert np.array_equal(t, pmcdt.delaunay(p[perm]))
    assert sorted(order.tolist()) == list(range(len(tri)))
    for k, row in zip(order.tolist(), t.tolist()):
        assert sorted(row) == sorted(relabelled[k].tolist())


def test_readme_core_example_runs_as_written():
    """The README's first Python block (the core's convention) is a doctest that must pass."""
    import doctest
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = text.split("## The canonical Delaunay core", 1)[1].split("```python", 1)[1]
    block = block.split("```", 1)[0]
    test = doctest.DocTestParser().get_doctest(block, {}, "README", "README.md", 0)
    assert len(test.examples) >= 3
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0


def test_a_decoded_map_follows_the_convention_with_its_steiner_points_relabelled():
    """`decode` relabels the originals first: its triangles, faces and half-edge twins stay in
    the convention and consistent (twins reverse each other; rings still close)."""
    from pathlib import Path

    from pmcdt.pipeline import Pipeline

    path = Path(__file__).resolve().parent / "data" / "real" / "nl-gemeenten.topo.json"
    res = Pipeline(profile="paper", budget=None, read_options={"layer": "gm_features"}).encode(path)
    assert res.steiner > 0
    dm = pmcdt.decode(res.data)
    check_convention(dm.points, dm.triangles)
    h = dm._halfedges
    inner = np.flatnonzero(h >= 0)
    assert np.array_equal(h[h[inner]], inner)
    tri = dm.triangles.reshape(-1)
    nxt = np.arange(len(tri)) + np.where(np.arange(len(tri)) % 3 == 2, -2, 1)
    assert np.array_equal(tri[inner], tri[nxt[h[inner]]])
    assert len(dm.feature_polygons()) == len(res.planar_map.features.ids)
    for name in ("triangles", "triangle_face", "edges", "constraints"):
        assert getattr(dm, name).dtype == np.int32, name
