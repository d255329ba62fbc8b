"""The compiled node order (pmcdt.codec.order) against the plain Python reference.

The order decides which deltas the node coder sees; the reference (tests/reference_order.py)
is the walk the encoder ran in Python before it was compiled, with its distance ties made
explicit (the smaller index).  Graphs with many equal distances (lattices), several
components, isolated nodes, preferred edges and Steiner chains; and the real maps.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import reference_order as ref
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from pmcdt.codec.order import boundary_walk, stream_order

DATA = Path(__file__).resolve().parent / "data"


@st.composite
def graphs(draw):
    """Points on a small lattice (ties everywhere) and random edges between them."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(1, 40))
    side = draw(st.sampled_from([4, 8, 1000]))
    flat = rng.choice(side * side, size=min(n, side * side), replace=False)
    pts = np.stack([flat // side, flat % side], axis=1).astype(np.int64)
    n = len(pts)
    m = draw(st.integers(0, 2 * n))
    e = rng.integers(0, n, size=(m, 2))
    e = e[e[:, 0] != e[:, 1]]
    k = draw(st.integers(0, len(e)))
    prefer = e[rng.permutation(len(e))[:k]] if len(e) else e
    return pts, e.astype(np.int64), prefer.astype(np.int64)


@settings(max_examples=examples(300), deadline=None)
@given(graphs())
def test_boundary_walk_equals_the_reference(g):
    pts, edges, prefer = g
    got = boundary_walk(pts, edges, prefer)
    assert sorted(got.tolist()) == list(range(len(pts)))
    assert got.tolist() == ref.boundary_walk(pts, edges, prefer).tolist()


@st.composite
def chained_maps(draw):
    """Originals joined by segments, some split by Steiner points (degree-2 chains)."""
    pts, edges, prefer = draw(graphs())
    n0 = len(pts)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    extra, out = [], []
    nxt = n0
    for a, b in edges.tolist():
        k = int(rng.integers(0, 3))
        chain = [a] + list(range(nxt, nxt + k)) + [b]
        nxt += k
        extra += [(int(rng.integers(2000, 3000)), int(rng.integers(2000, 3000)))
                  for _ in range(k)]
        out += list(zip(chain, chain[1:]))
    stray = draw(st.integers(0, 3))  # Steiner points on no chain
    extra += [(3000 + i, 3000) for i in range(stray)]
    allpts = np.concatenate([pts, np.array(extra, np.int64).reshape(-1, 2)])
    return allpts, n0, np.array(out, np.int64).reshape(-1, 2), prefer


@settings(max_examples=examples(300), deadline=None)
@given(chained_maps())
def test_stream_order_equals_the_reference(m):
    pts, n0, map_edges, prefer = m
    got = stream_order(pts, n0, map_edges, prefer)
    assert sorted(got.tolist()) == list(range(len(pts)))
    assert got.tolist() == ref.stream_order(pts, n0, map_edges, prefer).tolist()


@pytest.mark.parametrize("path, layer", [("real/countries-110m.json", "countries"),
                                         ("real/nl-gemeenten.topo.json", "gm_features"),
                                         ("real/sids2/sids2.shp", None)])
def test_real_maps_get_the_reference_order(path, layer):
    import pmcdt
    from pmcdt.codec.stream import _pairs
    from pmcdt.embed import embed
    from pmcdt.geometry import edge_keys
    from pmcdt.pipeline import triangulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = pmcdt.read(DATA / path, layer=layer, on_error="warn")
    for budget in (0, 64):  # explicit constraints; Steiner chains
        tm = embed(pm, triangulate(pm, budget=budget))
        me = _pairs(np.unique(edge_keys(tm.map_edges)))
        cons = (_pairs(edge_keys(tm.constraints)) if len(tm.constraints)
                else np.empty((0, 2), np.int64))
        got = stream_order(tm.points, tm.n_original, me, cons)
        assert got.tolist() == ref.stream_order(tm.points, tm.n_original, me, cons).tolist()


def test_indices_out_of_range_are_errors():
    with pytest.raises(ValueError, match="edges: node index"):
        boundary_walk([[0, 0], [1, 1]], [[0, 2]])
    with pytest.raises(ValueError, match="n_original"):
        stream_order([[0, 0]], 2, [])


@settings(max_examples=examples(20), deadline=None)
@given(seed=st.integers(0, 2**32 - 1), spread=st.sampled_from([20, 200, 2**29]),
       k=st.integers(50, 400))
def test_many_islands_equal_the_reference(seed, spread, k):
    """Many components (the bucket search and its fall-back to component boxes), on a coarse
    lattice (equal distances) or spread over the whole grid; found slow: 8,000 islands took
    1.6 s when every jump sorted every component."""
    rng = np.random.default_rng(seed)
    base = rng.integers(0, spread, size=(k, 2)) * 4
    base = np.unique(base, axis=0)
    # Each island a triangle (3 nodes, 3 edges), some a lone segment.
    pts = np.concatenate([base, base + [1, 0], base + [0, 1]])
    m = len(base)
    tri = np.stack([np.arange(m), np.arange(m) + m, np.arange(m) + 2 * m], axis=1)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[::2, [2, 0]]])
    order = rng.permutation(len(pts))  # node indices not in space order
    inv = np.empty_like(order)
    inv[order] = np.arange(len(order))
    pts, edges = pts[order], inv[edges]
    got = boundary_walk(pts, edges)
    assert got.tolist() == ref.boundary_walk(pts, edges).tolist()
