"""The .pmcdt container and both profiles, on synthetic triangulated maps.

A triangulated map here is the canonical Delaunay triangulation of random grid
points with a random subset of its edges marked as map edges; the regions they
cut out get random features (or none).  The checks compare decoded maps by
coordinates, so they hold whatever node order a profile chose.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import pmcdt
from pmcdt import _core
from pmcdt.codec import Grid, StreamError, TriangulatedMap, decode, encode, section_sizes
from pmcdt.codec.container import unpack

DATA = Path(__file__).resolve().parent / "data"


def make_map(seed: int, n: int = 300, span: int = 200, density: float = 0.3,
             n_steiner: int = 0) -> TriangulatedMap:
    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, span, (n, 2)), axis=0)
    rng.shuffle(pts)
    tri = pmcdt.delaunay(pts)
    edges = pmcdt.triangle_edges(tri, len(pts))
    bits = (rng.random(len(edges)) < density).astype(np.uint8)
    region, n_regions = _core.label_regions(tri, edges, bits, len(pts))
    rfeat = rng.integers(-1, max(1, n_regions // 2), n_regions)
    used = np.unique(rfeat[rfeat >= 0])
    renum = np.full(n_regions + 1, -1)
    renum[used] = np.arange(len(used))
    tri_feature = np.where(rfeat[region] >= 0, renum[rfeat[region]], -1)
    features = [{"id": f"F{i}", "properties": {"name": f"feature {i}", "rank": int(i),
                                                "ratio": i / 7, "note": None}}
                for i in range(len(used))]
    return TriangulatedMap(pts.astype(np.int64), len(pts) - n_steiner, edges[bits.astype(bool)],
                           tri, tri_feature, features, Grid((10.0, 20.0), (0.5, 0.25), None))


def face_by_coords(points, triangles, faces, features) -> dict:
    """{sorted triangle coordinates: feature id or None}."""
    out = {}
    for t, f in zip(np.asarray(triangles).tolist(), np.asarray(faces).tolist()):
        key = tuple(sorted(tuple(points[v]) for v in t))
        out[key] = None if f < 0 else features[f]["id"]
    return out


def expected(tm: TriangulatedMap) -> dict:
    pts = [tuple(p) for p in tm.points.tolist()]
    return face_by_coords(pts, tm.triangles, tm.triangle_feature, tm.features)


def decoded(d) -> dict:
    pts = [tuple(p) for p in d.points.tolist()]
    return face_by_coords(pts, d.triangles, d.triangle_face, d.features)


@pytest.mark.parametrize("profile", ["compact", "paper"])
@settings(max_examples=examples(25), deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.sampled_from([0.05, 0.3, 0.8]))
def test_round_trip_restores_every_triangle_face(profile, seed, density):
    tm = make_map(seed, density=density)
    d = decode(encode(tm, profile))
    assert decoded(d) == expected(tm)
    assert d.n_original == tm.n_original
    assert sorted(f["id"] for f in d.features) == sorted(f["id"] for f in tm.features)
    # Map edges come back as the same coordinate pairs.
    want = {frozenset((tuple(tm.points[a]), tuple(tm.points[b]))) for a, b in tm.map_edges}
    got = {frozenset((tuple(d.points[a]), tuple(d.points[b])))
           for a, b in d.edges[d.edge_is_map]}
    assert got == want


def test_profiles_decode_to_the_same_map():
    tm = make_map(7, n=800)
    a, b = decode(encode(tm, "compact")), decode(encode(tm, "paper"))
    assert decoded(a) == decoded(b)
    assert {f["id"]: f["properties"] for f in a.features} == \
        {f["id"]: f["properties"] for f in b.features}


def test_original_vertices_come_first_after_decoding():
    tm = make_map(11, n=400, n_steiner=0)
    # Declare the last 30 nodes Steiner points (the codec does not care where they lie).
    tm.n_original = len(tm.points) - 30
    d = decode(encode(tm, "compact"))
    steiner = {tuple(p) for p in tm.points[tm.n_original:].tolist()}
    assert {tuple(p) for p in d.points[d.n_original:].tolist()} == steiner
    assert not steiner & {tuple(p) for p in d.points[: d.n_original].tolist()}


def test_compact_is_smaller_than_paper():
    tm = make_map(5, n=2000, span=2000)
    assert len(encode(tm, "compact")) < len(encode(tm, "paper"))


def test_section_sizes_add_up():
    data = encode(make_map(3), "compact")
    sizes = section_sizes(data)
    assert sum(sizes.values()) == len(data)
    assert set(sizes) == {"container", "HEAD", "NODE", "EDGE", "CONS", "FACE", "ATTR", "END"}


def test_region_mixing_two_features_is_rejected():
    tm = make_map(2)
    tf = tm.triangle_feature.copy()
    inside = np.flatnonzero(tf >= 0)
    # Give one triangle of a feature another feature without a map edge between them.
    edges = pmcdt.triangle_edges(tm.triangles, len(tm.points))
    marked = np.isin(_keys(edges), _keys(tm.map_edges)).astype(np.uint8)
    region, _ = _core.label_regions(tm.triangles, edges, marked, len(tm.points))
    t = next(t for t in inside if (region == region[t]).sum() > 1)
    tf[t] = (tf[t] + 1) % len(tm.features) if len(tm.features) > 1 else -1
    tm.triangle_feature = tf
    with pytest.raises(ValueError, match="do not separate"):
        encode(tm)


def _keys(e):
    e = np.sort(np.asarray(e, dtype=np.int64), axis=1)
    return (e[:, 0] << 32) | e[:, 1]


# --------------------------------------------------------------- corrupt streams
@pytest.fixture(scope="module")
def small_streams():
    tm = make_map(9, n=40, span=40, density=0.4)
    return {p: encode(tm, p) for p in ("compact", "paper")}


@pytest.mark.parametrize("profile", ["compact", "paper"])
def test_every_flipped_byte_is_rejected(small_streams, profile):
    data = small_streams[profile]
    for i in range(len(data)):
        for mask in (0x01, 0x80, 0xFF):
            bad = bytearray(data)
            bad[i] ^= mask
            with pytest.raises(StreamError):
                decode(bytes(bad))


@pytest.mark.parametrize("profile", ["compact", "paper"])
def test_every_truncation_is_rejected(small_streams, profile):
    data = small_streams[profile]
    for n in range(len(data)):
        with pytest.raises(StreamError):
            decode(data[:n])
    with pytest.raises(StreamError, match="after the end"):
        decode(data + b"\0")


@pytest.mark.parametrize("foreign", [b"", b'{"type": "Topology"}',
                                     b"\x89PNG\r\n\x1a\n" + bytes(40), bytes(range(256))])
def test_foreign_data_is_rejected(foreign):
    with pytest.raises(StreamError, match="container"):
        decode(foreign)


def test_error_names_the_section(small_streams):
    data = bytearray(small_streams["compact"])
    # The NODE payload starts after magic+version (12), HEAD's tag, length, payload and CRC.
    head_len = int.from_bytes(data[16:20], "little")
    node_payload = 12 + 8 + head_len + 4 + 8
    data[node_payload + 2] ^= 0x10
    with pytest.raises(StreamError, match="section NODE: checksum"):
        decode(bytes(data))


# --------------------------------------------------------------- entropy coders
@settings(max_examples=examples(50), deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2**30 - 1), st.integers(0, 2**30 - 1), st.booleans()),
                min_size=1, max_size=300))
def test_node_coder_round_trips_any_coordinates(rows):
    xy = np.array([[x, y] for x, y, _ in rows], dtype=np.int64)
    flags = np.array([s for *_, s in rows], dtype=np.uint8)
    got_xy, got_flags = _core.decode_nodes(_core.encode_nodes(xy, flags), len(rows))
    assert np.array_equal(got_xy, xy) and np.array_equal(got_flags, flags)


@settings(max_examples=examples(50), deadline=None)
@given(st.lists(st.integers(-1, 40), max_size=300))
def test_region_coder_round_trips_first_appearance_sequences(raw):
    seen, seq = 0, []
    for v in raw:  # turn arbitrary ints into a valid first-appearance sequence
        f = -1 if v < 0 else min(v, seen)
        seen += f == seen
        seq.append(f)
    arr = np.array(seq, dtype=np.int64)
    assert np.array_equal(_core.decode_regions(_core.encode_regions(arr), len(arr)), arr)


def test_region_coder_rejects_out_of_order_features():
    with pytest.raises(ValueError, match="first-appearance"):
        _core.encode_regions(np.array([1, 0], dtype=np.int64))


@settings(max_examples=examples(60), deadline=None)
@given(st.lists(st.tuples(st.integers(-300, 300), st.integers(-300, 300),
                          st.lists(st.tuples(st.floats(0, 1), st.integers(-3, 3)), max_size=3)),
                min_size=2, max_size=60),
       st.integers(2**20, 2**29))
def test_node_coder_round_trips_steiner_points_on_and_off_segments(steps, base):
    """Steiner points right after a segment's end, at any position along it and up to three
    cells across (two is the most the 'on segment' mode takes), ends of the segment included."""
    xy, flags = [(base, base)], [0]
    for dx, dy, steiner in steps:
        ax, ay = xy[max(i for i, f in enumerate(flags) if f == 0)]
        bx, by = ax + dx, ay + dy
        if (dx, dy) == (0, 0):
            continue
        xy.append((bx, by))
        flags.append(0)
        for frac, off in steiner:
            t = frac
            xy.append((round(ax + t * dx) + off, round(ay + t * dy)))
            flags.append(1)
    pts = np.array(xy, dtype=np.int64)
    f = np.array(flags, dtype=np.uint8)
    got, got_flags = _core.decode_nodes(_core.encode_nodes(pts, f), len(f))
    assert np.array_equal(got, pts) and np.array_equal(got_flags, f)


@settings(max_examples=examples(60), deadline=None)
@given(st.integers(2, 40), st.integers(0, 30),
       st.lists(st.tuples(st.integers(0, 69), st.integers(0, 69)), max_size=150))
def test_stream_order_is_a_permutation_of_any_graph(n_original, n_steiner, raw_edges):
    from pmcdt.codec.order import stream_order

    n = n_original + n_steiner
    edges = np.array([(a % n, b % n) for a, b in raw_edges if a % n != b % n],
                     dtype=np.int64).reshape(-1, 2)
    pts = np.random.default_rng(n).permutation(4 * n * n)[:n]
    order = stream_order(np.stack([pts % (2 * n), pts // (2 * n)], axis=1), n_original, edges)
    assert sorted(order.tolist()) == list(range(n))


def test_steiner_points_on_segments_cost_less_than_deltas():
    rng = np.random.default_rng(0)
    originals = np.cumsum(rng.integers(-5000, 5000, (400, 2)), axis=0) + 2**28
    xy, flags = [], []
    for a, b in zip(originals[:-1], originals[1:]):
        xy.append(b)
        flags.append(0)
        xy.append(np.rint(a + rng.random() * (b - a)).astype(np.int64))
        flags.append(1)
    pts, f = np.array(xy, dtype=np.int64), np.array(flags, dtype=np.uint8)
    on_segment = len(_core.encode_nodes(pts, f))
    # The same points with the Steiner points first: no segment to code them on.
    swapped = pts.reshape(-1, 2, 2)[:, ::-1].reshape(-1, 2).copy()
    as_deltas = len(_core.encode_nodes(swapped, f.reshape(-1, 2)[:, ::-1].reshape(-1).copy()))
    assert on_segment < 0.85 * as_deltas


def test_non_canonical_triangles_are_rejected_up_front():
    """Regression (found by the server): a map on another valid triangulation of its points
    failed only in the encoder's self-check, with a confusing FACE error."""
    pts = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], np.int64)
    other = np.array([[0, 1, 2], [0, 2, 3]], np.int32)  # the canonical diagonal is 1-3
    square = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
    grid = Grid((0.0, 0.0), (1.0, 1.0))
    tm = TriangulatedMap(pts, 4, square, other, np.array([-1, -1]), [], grid)
    with pytest.raises(ValueError, match="not the canonical"):
        encode(tm)


@pytest.mark.parametrize("profile", ["compact", "paper"])
def test_a_map_without_features_round_trips(profile):
    pts = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], np.int64)
    tri = pmcdt.delaunay(pts)
    square = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
    tm = TriangulatedMap(pts, 4, square, tri, np.array([-1, -1]), [], Grid((0.0, 0.0), (1.0, 1.0)))
    d = decode(encode(tm, profile))
    assert d.features == [] and (d.triangle_face == -1).all()
    assert d.to_geojson() == {"type": "FeatureCollection", "features": []}


def test_equal_consecutive_originals_then_a_steiner_point_do_not_divide_by_zero():
    """Regression: the 'on segment' mode divided by the segment's length, which is zero when
    two originals in a row are equal (the encoder then crashed with SIGFPE)."""
    xy = np.array([[5, 5], [7, 9], [7, 9], [8, 9]], dtype=np.int64)
    flags = np.array([0, 0, 0, 1], dtype=np.uint8)
    got, _ = _core.decode_nodes(_core.encode_nodes(xy, flags), 4)
    assert np.array_equal(got, xy)


def test_random_payloads_never_crash_the_decoders():
    """Found by fuzzing: garbage that decodes two equal originals then an 'on segment'
    Steiner point.  Every decoder must answer garbage with ValueError, never a crash."""
    rng = np.random.default_rng(1)
    pts = np.unique(rng.integers(0, 40, (60, 2)), axis=0)
    tri = pmcdt.delaunay(pts)
    edges = pmcdt.triangle_edges(tri, len(pts))
    steiner = rng.integers(0, 2, len(pts)).astype(np.uint8)
    known = rng.integers(0, 2, len(edges)).astype(np.uint8)
    for _ in range(2000):
        data = b"\0" + rng.integers(0, 256, int(rng.integers(4, 300)), dtype=np.uint8).tobytes()
        n = int(rng.integers(1, 100))
        for fn, args in ((_core.decode_nodes, (data, n)), (_core.decode_regions, (data, n)),
                         (_core.decode_edge_bits, (data, edges, steiner, known)),
                         (_core.decode_constraints, (data, n % 40, edges, len(pts)))):
            try:
                fn(*args)
            except ValueError:
                pass


@pytest.mark.parametrize("seed", range(6))
def test_constraints_round_trip_against_the_delaunay_edges(seed):
    """CONS (compact): consecutive pairs cost a bit each, the others are gap-coded; any set
    of non-Delaunay pairs comes back exactly, in order (consecutive ones first)."""
    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, 60, (80, 2)), axis=0)
    rng.shuffle(pts)
    n = len(pts)
    edges = pmcdt.triangle_edges(pmcdt.delaunay(pts), n)
    dt = {tuple(e) for e in edges.tolist()}
    reach = [1, 3, 40][seed % 3]
    candidates = [(a, b) for a in range(n) for b in range(a + 1, min(n, a + 1 + reach))
                  if (a, b) not in dt]
    pick = sorted(c for c in candidates if rng.random() < 0.4)
    cons = np.array(pick, dtype=np.int32).reshape(-1, 2)
    data = _core.encode_constraints(cons, edges, n)
    got = _core.decode_constraints(data, len(cons), edges, n)
    consecutive = cons[cons[:, 1] == cons[:, 0] + 1]
    others = cons[cons[:, 1] != cons[:, 0] + 1]
    assert np.array_equal(got, np.concatenate([consecutive, others]))


def test_constraint_coder_rejects_delaunay_edges_and_unsorted_pairs():
    pts = np.array([[0, 2], [10, 2], [5, 3], [5, 1]])
    edges = pmcdt.triangle_edges(pmcdt.delaunay(pts), 4)
    assert [0, 1] not in edges.tolist()  # the short diagonal (2, 3) wins
    _core.encode_constraints(np.array([[0, 1]], np.int32), edges, 4)
    with pytest.raises(ValueError, match=r"\(2, 3\) is a Delaunay edge"):
        _core.encode_constraints(np.array([[2, 3]], np.int32), edges, 4)
    with pytest.raises(ValueError, match="sorted"):
        _core.encode_constraints(np.array([[0, 1], [0, 1]], np.int32), edges, 4)


def test_hybrid_stream_sends_no_steiner_point_and_few_constraint_bytes():
    """The default encoding ("auto" budget): no Steiner point, and the CONS section costs
    well under a byte per constraint (they join consecutive nodes of the walk)."""
    pm = pmcdt.read(DATA / "real/nl-gemeenten.topo.json", layer="gm_features")
    data = pmcdt.encode(pm)
    d = pmcdt.decode(data)
    assert d.n_original == len(d.points) and len(d.constraints) > 50
    assert len(unpack(data)["CONS"]) < len(d.constraints)
    paper = pmcdt.decode(pmcdt.encode(pm, profile="paper"))
    assert len(paper.constraints) == 0 and len(paper.points) > paper.n_original


def test_walk_takes_constraint_edges_first():
    """A junction with a constraint and a plain edge: the walk continues along the
    constraint, so it joins consecutive nodes (a fraction of a bit in CONS)."""
    from pmcdt.codec.order import boundary_walk

    #   0 - 1 - 2      node 1 is a junction: 1-2 and 1-3 both continue the walk
    #       |
    #       3
    pts = np.array([[0, 0], [10, 0], [20, 0], [10, -10]])
    edges = np.array([[0, 1], [1, 2], [1, 3]])
    plain = boundary_walk(pts, edges).tolist()
    assert plain[:3] == [0, 1, 2]  # by index
    preferred = boundary_walk(pts, edges, prefer=np.array([[3, 1]])).tolist()
    assert preferred[:3] == [0, 1, 3]
    assert sorted(preferred) == [0, 1, 2, 3]


@pytest.mark.parametrize("profile, lie", [("compact", "nodes"), ("compact", "faces"),
                                          ("paper", "faces"), ("compact", "attributes"),
                                          ("paper", "attributes")])
def test_the_self_check_catches_a_stream_that_does_not_decode_to_the_map(monkeypatch, profile,
                                                                         lie):
    """The encoder's self-check reuses its own triangulation only when the decoded nodes and
    constraints are its own: a section written wrong (a node moved, every face given another
    feature, an attribute table that does not read back) still fails it."""
    from pmcdt.codec import stream as S

    tm = make_map(4, density=0.4)
    F = len(tm.features)

    def other(rfeat):  # every face with a feature gets the next feature
        return np.ascontiguousarray(np.where(rfeat >= 0, (rfeat + 1) % F, -1))

    if lie == "nodes":
        real = S._core.encode_nodes

        def moved(P, steiner, *version):
            P = P.copy()
            P[len(P) // 2] += 1  # (span 200: a free grid point nearby is likely; any lie fails)
            return real(P, steiner, *version)
        monkeypatch.setattr(S._core, "encode_nodes", moved)
    elif lie == "faces" and profile == "compact":
        real_regions = S._core.encode_regions

        def filled(r):  # a hole after the first face of feature 0 given to feature 0 (the
            r = r.copy()  # coder wants features in order of first appearance)
            r[np.flatnonzero(r == -1)[np.flatnonzero(r == -1) > np.argmax(r == 0)][0]] = 0
            return real_regions(r)
        monkeypatch.setattr(S._core, "encode_regions", filled)
    elif lie == "faces":
        real_seeds = S._paper_seeds
        monkeypatch.setattr(S, "_paper_seeds", lambda P, tri, region, rfeat: real_seeds(
            P, tri, region, other(rfeat)))
    else:
        monkeypatch.setattr(S, "written_table", lambda raw: {"read back": "otherwise"})
    with pytest.raises((AssertionError, StreamError), match="self-check failed|section"):
        encode(tm, profile)
