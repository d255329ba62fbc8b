"""Progressive streams: every level decodes to its level's map, the last to the single stream's.

A level's map is valid and within its tolerance (tests/test_levels.py checks that exactly);
here every decoded level must be that map, node for node, edge for edge, and triangle by
triangle the same feature, and the last level exactly the map of the single-level stream.
"""

from __future__ import annotations

import hashlib
import json
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples
from test_levels import default_levels, raster_maps, wiggly_maps
from test_planarmap import MAPS, load

import pmcdt
from pmcdt.codec import StreamError
from pmcdt.codec import progressive as P
from pmcdt.codec.attributes import json_value
from pmcdt.embed import triangle_features
from pmcdt.geometry import point_keys
from pmcdt.levels import build_levels
from pmcdt.levels.stream import encode_progressive

_STREAMS: dict[str, bytes] = {}
WEB = Path(__file__).resolve().parents[1] / "web"


def stream(name: str) -> bytes:
    """The progressive stream of a shared map's default hierarchy, encoded once."""
    if name not in _STREAMS:
        _STREAMS[name] = encode_progressive(load(name), hierarchy=default_levels(name))
    return _STREAMS[name]


def coordinate_triangles(points, triangles) -> np.ndarray:
    """Triangles as sorted rows of sorted vertex keys: comparable across node numberings."""
    t = np.sort(point_keys(points)[np.asarray(triangles, dtype=np.int64)], axis=1)
    return t[np.lexsort(t.T[::-1])]


def coordinate_edges(points, edges) -> np.ndarray:
    """Edges as sorted rows of their two vertex keys, rows in order."""
    k = np.sort(point_keys(points)[np.asarray(edges, dtype=np.int64)].reshape(-1, 2), axis=1)
    return k[np.lexsort(k.T[::-1])]


def map_edge_keys(dm) -> np.ndarray:
    return coordinate_edges(dm.points, dm.edges[dm.edge_is_map])


def triangle_ids(dm, by_index: bool = False) -> list:
    """The id (or index) of the feature of every triangle, triangles in coordinate order."""
    t = np.sort(point_keys(dm.points)[dm.triangles.astype(np.int64)], axis=1)
    order = np.lexsort(t.T[::-1])
    faces = dm.triangle_face[order].tolist()
    return faces if by_index else [None if f < 0 else dm.features[f]["id"] for f in faces]


def same_map(a, b, by_index: bool = False) -> None:
    """Two decoded maps equal up to node numbering (and feature numbering unless
    `by_index`: then their features are numbered alike, as in two decodes of one stream)."""
    assert np.array_equal(np.sort(point_keys(a.points)), np.sort(point_keys(b.points)))
    assert np.array_equal(coordinate_triangles(a.points, a.triangles),
                          coordinate_triangles(b.points, b.triangles))
    assert np.array_equal(map_edge_keys(a), map_edge_keys(b))
    assert triangle_ids(a, by_index) == triangle_ids(b, by_index)


@pytest.mark.parametrize("name", list(MAPS))
def test_every_level_decodes_to_its_levels_map(name):
    assert_levels_decode(load(name), default_levels(name), stream(name))


@settings(max_examples=examples(30), deadline=None)
@given(raster_maps())
def test_random_maps_every_level_decodes_exactly(case):
    pm, tolerances = case
    levels = build_levels(pm, tolerances=tolerances, progress=False)
    data = encode_progressive(pm, hierarchy=levels)  # checks its last level itself
    assert_levels_decode(pm, levels, data)
    same_map(pmcdt.decode(data), pmcdt.decode(pmcdt.encode(pm)))


@settings(max_examples=examples(12), deadline=None)
@given(wiggly_maps())
def test_wiggly_maps_every_level_decodes_exactly(case):
    pm, tolerances = case
    levels = build_levels(pm, tolerances=tolerances, progress=False)
    assert_levels_decode(pm, levels, encode_progressive(pm, hierarchy=levels))


def assert_levels_decode(pm, levels, data) -> None:
    """Every level of `data` is its level's map: nodes, map edges, feature per triangle."""
    info = P.level_info(data)
    assert [r["tolerance"] for r in info] == [lv.tolerance for lv in levels]
    assert [r["bytes"] for r in info] == sorted(r["bytes"] for r in info)
    ids = [json_value(i) for i in pm.features.ids]
    for k, lv in enumerate(levels):
        dm = pmcdt.decode(data, level=k)
        m = lv.map
        assert np.array_equal(np.sort(point_keys(dm.points)), point_keys(m.points))
        assert np.array_equal(map_edge_keys(dm), coordinate_edges(m.points, m.segments))
        # The feature of every triangle from the level's own segment sides.
        node = np.argsort(point_keys(dm.points))[np.searchsorted(
            np.sort(point_keys(dm.points)), point_keys(m.points))]
        sides = np.where(m.segment_faces >= 0,
                         lv.feature_index[np.maximum(m.segment_faces, 0)], -1)
        want_f = triangle_features(dm.points, dm.triangles, node[m.segments], sides)
        got_ids = [None if f < 0 else dm.features[f]["id"] for f in dm.triangle_face.tolist()]
        assert got_ids == [None if f < 0 else ids[f] for f in want_f.tolist()]


@pytest.mark.parametrize("name", list(MAPS))
def test_last_level_is_the_single_level_stream(name):
    pm, data = load(name), stream(name)
    last, single = pmcdt.decode(data), pmcdt.decode(pmcdt.encode(pm))
    same_map(last, single)
    key = lambda f: repr(f)  # noqa: E731
    assert sorted(map(key, last.features)) == sorted(map(key, single.features))
    if name in ("counties", "countries-50m", "nl-gemeenten"):  # the target on the real maps
        assert len(data) <= 1.15 * len(pmcdt.encode(pm))


@pytest.mark.parametrize("name", ["nl-gemeenten", "columbus", "nested"])
def test_prefix_and_refinements_give_each_level(name):
    data = stream(name)
    info = P.level_info(data)
    last = pmcdt.decode(data)
    for r in info:
        k = r["level"]
        want = pmcdt.decode(data, level=k)
        same_map(P.decode_progressive(data[: r["bytes"]], prefix=True), want, by_index=True)
        cut = P.level_stream(data, k)
        same_map(pmcdt.decode(cut), want)
        assert pmcdt.decode(cut).features == last.features  # attributes sent once, whole
        pm = P.open_progressive(cut)
        pm.refine(P.refinement_stream(data, k))
        same_map(pm.decoded(), last)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), name=st.sampled_from(["columbus", "nl-gemeenten"]))
def test_random_insertion_orders_give_the_same_triangulation(seed, name):
    s = P.open_progressive(stream(name), level=1).state
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(s.points))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    segs = np.sort(inv[s.segments], axis=1)
    segs = segs[rng.permutation(len(segs))]
    segs = segs[np.lexsort((segs[:, 1], segs[:, 0]))]
    again, _, _ = P.triangulate(s.points[perm], segs, "REFN", 0)
    assert np.array_equal(coordinate_triangles(again.points, again.triangles),
                          coordinate_triangles(s.points, s.triangles))


# ---------------------------------------------------------------------------- hostile

def _repack(data: bytes, edit) -> bytes:
    """The stream's sections (END dropped) edited by `edit(list of [tag, payload])`, repacked
    with every checksum recomputed."""
    found = [[t, p] for t, p, _ in P._walk(data)]
    edit(found)
    out = P.MAGIC + struct.pack("<HH", *P.VERSION) + b"".join(P._section(t, p) for t, p in found)
    return out + P._section("END ", struct.pack("<I", zlib.crc32(out)))


def _crafted(data: bytes, values: dict, faces=None) -> bytes:
    """A first refinement coded from `values` (and face symbols), cut where `refine` rejects."""
    pm = P.open_progressive(data, level=0)
    w = P._Writer(values, faces or (lambda prediction, **_: np.zeros(len(prediction))))
    try:
        P.refine(pm.state, w.get, pm.n_features)
    except StreamError:
        pass
    payload = w.enc.finish()
    return _repack(data, lambda s: s.__setitem__(6, ["REFN", payload]))


def _zero_counts(data: bytes) -> list[tuple[int, int]]:
    """(context, 0) for every edge of level 0: no vertex comes back."""
    s = P.open_progressive(data, level=0).state
    d = s.points[s.segments[:, 1]] - s.points[s.segments[:, 0]]
    return [(int(c), 0) for c in P.C_COUNT + P.size_class(np.abs(d).max(axis=1))]


def _raw(data: bytes, symbols: list[tuple[int, int]]) -> bytes:
    """A first refinement of the given (context, value) symbols, coded as they are."""
    from pmcdt import _core

    e = _core.SymbolEncoder(P.N_CONTEXTS)
    e.put(np.array([c for c, _ in symbols], np.int32), np.array([v for _, v in symbols]))
    payload = e.finish()
    return _repack(data, lambda s: s.__setitem__(6, ["REFN", payload]))


def _no_change(data: bytes, **chains) -> dict:
    n = len(P.open_progressive(data, level=0).state.segments)
    v = {"counts": np.zeros(n, np.int64), "inserted nodes": np.empty(0, np.int64),
         "chain count": [0], "chain lengths": [], "chain x": [], "chain y": []}
    v.update(chains)
    return v


def hostile_cases() -> list[tuple[str, bytes, str, str]]:
    """(name, stream, section, words of the message) of streams a decoder must reject."""
    data = stream("nl-gemeenten")
    s = P.open_progressive(data, level=0).state
    a, b = s.points[s.segments[0, 0]], s.points[s.segments[0, 1]]
    far = s.points[np.argmax(np.abs(s.points - a).sum(axis=1))]
    n = len(s.segments)
    counts = np.zeros(n, np.int64)
    counts[0] = 1
    L = int(np.abs(b - a).max())
    on_a = {"counts": counts, "inserted nodes": [[-(L // 2), 0]]}  # t = 0: node a again
    return [
        ("truncated refinement", _repack(data, lambda x: x[6].__setitem__(1, x[6][1][:3])),
         "REFN", "short"),
        ("more vertices than bytes", _crafted(data, _no_change(data, counts=np.full(
            n, 10**6, np.int64))), "REFN", "can hold"),
        ("more chains than bytes", _raw(data, [*_zero_counts(data), (P.C_CHAINS, 10**9)]),
         "REFN", "more chains"),
        ("inserted node on a node", _crafted(data, {**_no_change(data), **on_a}), "REFN",
         "already a node"),
        ("a map edge twice", _crafted(data, _no_change(
            data, **{"chain count": [1], "chain lengths": [0], "chain x": [a[0], b[0] - a[0]],
                     "chain y": [a[1], b[1] - a[1]]})), "REFN", "twice"),
        ("a chain across the map", _crafted(data, _no_change(
            data, **{"chain count": [1], "chain lengths": [0],
                     "chain x": [a[0], far[0] - a[0]], "chain y": [a[1], far[1] - a[1]]})),
         "REFN", "do not fit"),
        ("a chain off the grid", _crafted(data, _no_change(
            data, **{"chain count": [1], "chain lengths": [0], "chain x": [-5, 3],
                     "chain y": [1, 1]})), "REFN", "off the grid"),
        ("a face names an unnumbered feature", _crafted(
            data, _no_change(data), lambda prediction, **_: np.full(len(prediction), 10**6)),
         "REFN", "not yet numbered"),
        ("more features than the header", _crafted(
            data, _no_change(data), lambda prediction, **_: np.ones(len(prediction))), "REFN",
         "the header says"),
        ("tolerances not decreasing", _repack(data, lambda x: x[5].__setitem__(
            1, P._varint(3) + struct.pack("<2d", 1.0, 2.0))), "LEVS", "decreasing"),
        ("more refinements than levels", _repack(data, lambda x: x.insert(6, x[6])), "REFN",
         "level table"),
        ("no attributes", _repack(data, lambda x: x.pop()), "ATTR", "expected"),
        ("a section after the attributes", _repack(data, lambda x: x.append(["REFN", b""])),
         "ATTR", "after ATTR"),
        ("a base of another map", P._pack([("BASE", P._varint(0) + b"\0\0\0\0")]), "BASE",
         "another stream"),
    ]


@pytest.mark.parametrize("case", hostile_cases(), ids=lambda c: c[0])
def test_hostile_progressive_streams_are_rejected_naming_the_section(case):
    name, data, section, words = case
    with pytest.raises(StreamError) as e:
        if section == "BASE":
            P.open_progressive(stream("nl-gemeenten"), level=0).refine(data)
        else:
            pmcdt.decode(data, level=1)
    assert e.value.section == section
    assert words is None or words in str(e.value)


def test_level_of_a_single_level_stream_is_refused():
    with pytest.raises(ValueError, match="progressive"):
        pmcdt.decode(pmcdt.encode(load("columbus")), level=0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, P.N_CONTEXTS - 1),
                          st.integers(-(2**32) + 1, 2**32 - 1)), max_size=300))
def test_symbol_coder_round_trip(symbols):
    from pmcdt import _core

    ctx = np.array([c for c, _ in symbols], dtype=np.int32)
    vals = np.array([v for _, v in symbols], dtype=np.int64)
    e = _core.SymbolEncoder(P.N_CONTEXTS)
    e.put(ctx[: len(ctx) // 2], vals[: len(ctx) // 2])  # two batches: the state carries over
    e.put(ctx[len(ctx) // 2:], vals[len(ctx) // 2:])
    d = _core.SymbolDecoder(e.finish(), P.N_CONTEXTS)
    assert d.get(ctx).tolist() == vals.tolist()
    with pytest.raises(ValueError, match="context"):
        d.get(np.array([P.N_CONTEXTS], dtype=np.int32))


# ---------------------------------------------------------------------------- browser decoder

def level_digest(state) -> dict:
    """What web/tools/levels_digest.js prints of a level: a SHA-256 of its triangles (sorted
    "x,y" nodes and the feature, lines sorted) and its map-edge count."""
    P, T = state.points, np.asarray(state.triangles, dtype=np.int64)
    lines = []
    for t, f in zip(T.tolist(), state.triangle_face.tolist(), strict=True):
        v = sorted((int(P[i, 0]), int(P[i, 1])) for i in t)
        lines.append(",".join(str(c) for p in v for c in p) + f",{f}")
    sha = hashlib.sha256("\n".join(sorted(lines)).encode()).hexdigest()
    return {"sha": sha, "edges": len(state.segments)}


def test_browser_refinements_by_insertion_equal_every_level_of_every_shared_map(tmp_path):
    """The browser decoder inserts each refinement's nodes into the triangulation it holds:
    every level of every shared map must be Python's, triangle for triangle, and the same as
    the browser decoder's own triangulation from scratch."""
    names = list(MAPS)
    paths = []
    for name in names:
        paths.append(tmp_path / f"{name}.pmcdt")
        paths[-1].write_bytes(stream(name))
    r = subprocess.run(["node", str(WEB / "tools" / "levels_digest.js"), *map(str, paths)],
                       cwd=WEB, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, f"node failed:\n{r.stderr}"
    for name, line in zip(names, r.stdout.splitlines(), strict=True):
        got = json.loads(line)
        pm = P.open_progressive(stream(name), level=0)
        want = [level_digest(pm.state)]
        while pm.pending:
            pm.apply(pm.pending.pop(0))
            want.append(level_digest(pm.state))
        assert got["inserted"] == want, name
        assert got["scratch"] == want, name
