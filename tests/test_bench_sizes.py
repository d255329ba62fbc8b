"""Smoke tests of the format writers of bench/sizes.py (bench/_sizes_formats.py).

Each writer is checked by reading its output back with an independent reader (a small TopoJSON
and varint decoder written here, shapely, geobuf's decoder, GDAL, Draco's decoder) and comparing
with the map it was given, on small real maps.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
sys.path.insert(0, str(ROOT / "bench"))

fmt = pytest.importorskip("_sizes_formats")



# ---------------------------------------------------------------------------- independent readers
def read_varints(data: bytes) -> list[int]:
    out, v, shift = [], 0, 0
    for byte in data:
        v |= (byte & 0x7F) << shift
        shift += 7
        if not byte & 0x80:
            out.append(v)
            v, shift = 0, 0
    assert shift == 0, "truncated varint"
    return out


def unzigzag(u: int) -> int:
    return u >> 1 if u % 2 == 0 else -((u + 1) >> 1)


def topo_rings(topo: dict, name: str) -> list[list[list[tuple[int, int]]]]:
    """Per geometry, its rings as closed coordinate lists (quantized topology)."""
    arcs = [np.cumsum(np.asarray(a, np.int64), axis=0).tolist() for a in topo["arcs"]]

    def ring(refs):
        pts: list = []
        for r in refs:
            a = arcs[r] if r >= 0 else arcs[~r][::-1]
            pts.extend(a if not pts else a[1:])
        return [tuple(p) for p in pts]

    out = []
    for g in topo["objects"][name]["geometries"]:
        polys = [g["arcs"]] if g["type"] == "Polygon" else g["arcs"]
        out.append([ring(r) for p in polys for r in p])
    return out


def same_cycle(a: list, b: list) -> bool:
    """Whether two closed rings are the same cycle (any start, either direction)."""
    a, b = a[:-1], b[:-1]
    if len(a) != len(b) or not a:
        return len(a) == len(b)
    for cand in (b, b[::-1]):
        if a[0] in cand:
            k = cand.index(a[0])
            if cand[k:] + cand[:k] == a:
                return True
    return False


# ---------------------------------------------------------------------------- integers
def test_varints_read_back_and_match_a_plain_encoder():
    rng = np.random.default_rng(4)
    values = np.concatenate([rng.integers(0, 1 << 40, 500), [0, 1, 127, 128, 16383, 16384]])
    data = fmt.varints(values)
    assert read_varints(data) == values.tolist()
    plain = bytearray()
    for v in values.tolist():
        while v >= 0x80:
            plain.append((v & 0x7F) | 0x80)
            v >>= 7
        plain.append(v)
    assert data == bytes(plain)
    with pytest.raises(ValueError):
        fmt.varints(np.array([-1]))


def test_zigzag_inverts():
    v = np.arange(-300, 301)
    assert [unzigzag(u) for u in fmt.zigzag(v).tolist()] == v.tolist()
    assert sorted(fmt.zigzag(v).tolist()) == list(range(601))


def test_order0_entropy_matches_the_formula():
    v = np.array([3, 3, 3, 3, 7, 7, 9, 11])
    p = {3: 4 / 8, 7: 2 / 8, 9: 1 / 8, 11: 1 / 8}
    expected = -sum(np.log2(p[x]) for x in v.tolist()) / 8
    assert fmt.order0_entropy_bytes(v) == pytest.approx(expected)
    assert fmt.order0_entropy_bytes(np.arange(256)) == pytest.approx(256.0)


def test_arc_varint_stream_rebuilds_the_arcs():
    rng = np.random.default_rng(7)
    arcs = [np.cumsum(rng.integers(-50, 50, (n, 2)), axis=0) + 1000 for n in (2, 5, 9, 3)]
    f = fmt.arc_figures(arcs)
    vals = read_varints(f["varint_stream"])
    pos, prev, back = 0, np.zeros(2, np.int64), []
    while pos < len(vals):
        n = vals[pos]
        start = prev + [unzigzag(vals[pos + 1]), unzigzag(vals[pos + 2])]
        d = np.array([unzigzag(u) for u in vals[pos + 3: pos + 3 + 2 * (n - 1)]]).reshape(-1, 2)
        a = np.vstack([start, start + np.cumsum(d, axis=0)]) if n > 1 else start[None]
        back.append(a)
        prev = a[-1]
        pos += 3 + 2 * (n - 1)
    assert len(back) == len(arcs)
    assert all(np.array_equal(a, b) for a, b in zip(arcs, back))
    assert f["points"] == 19 and f["entropy"] > 0


# ---------------------------------------------------------------------------- TopoJSON
def test_extract_object_keeps_the_geometry_and_reindexes():
    topo = json.loads((DATA / "real" / "nl-gemeenten.topo.json").read_text())
    name = "gm_features"
    geo, kept = fmt.extract_object(topo, name, attributes=False)
    att, _ = fmt.extract_object(topo, name, attributes=True)
    assert len(geo["arcs"]) == len(kept) < len(topo["arcs"])  # nl_features' own arcs dropped
    assert geo["transform"] == topo["transform"]
    orig = topo_rings(topo, name)
    assert topo_rings(geo, name) == orig
    assert topo_rings(att, name) == orig
    for g in geo["objects"][name]["geometries"]:
        assert "properties" not in g and "id" not in g
    assert [g.get("properties") for g in att["objects"][name]["geometries"]] == \
        [g.get("properties") for g in topo["objects"][name]["geometries"]]
    refs: list[int] = []
    for g in geo["objects"][name]["geometries"]:
        fmt._arc_refs(g["arcs"], refs)
    assert {r if r >= 0 else ~r for r in refs} == set(range(len(kept)))


@pytest.fixture(scope="module")
def columbus():
    from pmcdt import pipeline

    path = DATA / "real" / "columbus" / "columbus.shp"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = pipeline.planar_map_of(path)
    return pm, pm.feature_polygons()
def test_topology_from_map_rebuilds_every_ring_and_covers_every_segment(columbus):
    pm, polys = columbus
    topo, arcs = fmt.topology_from_map(pm, polys, name="m")
    rings = topo_rings(topo, "m")
    for k, g in enumerate(polys):
        parts = [g] if g.geom_type == "Polygon" else list(g.geoms)
        want = [[tuple(map(int, c)) for c in shapely.get_coordinates(r)]
                for p in parts for r in [p.exterior, *p.interiors]]
        assert len(rings[k]) == len(want)
        assert all(same_cycle(a, b) for a, b in zip(rings[k], want)), k
    keys = pm.points[:, 0] * (1 << 31) + pm.points[:, 1]
    edges = []
    for a in arcs:
        i = np.searchsorted(keys, a[:, 0] * (1 << 31) + a[:, 1])
        edges += [tuple(sorted(e)) for e in zip(i[:-1].tolist(), i[1:].tolist())]
    assert sorted(edges) == sorted(map(tuple, pm.segments.tolist()))  # each exactly once


# ---------------------------------------------------------------------------- feature formats
def test_geojson_geobuf_flatgeobuf_are_exact(columbus):
    pytest.importorskip("geobuf")
    _, polys = columbus
    gj = fmt.geojson_bytes(polys)
    back = [shapely.geometry.shape(f["geometry"]) for f in json.loads(gj)["features"]]
    assert all(shapely.equals_exact(np.array(back, dtype=object), polys, 0))
    feats = [{"id": k, "properties": {"n": k * 2}} for k in range(len(polys))]
    fc = json.loads(fmt.geojson_bytes(polys, feats))
    assert [f["properties"]["n"] for f in fc["features"]] == [k * 2 for k in range(len(polys))]
    gb = fmt.geobuf_bytes(gj)
    assert np.array_equal(fmt.geobuf_coordinates(gb), shapely.get_coordinates(polys))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fg = fmt.flatgeobuf_bytes(polys)
    assert all(shapely.equals_exact(fmt.flatgeobuf_geometries(fg), polys, 0))


def test_draco_is_checked_lossless_and_the_check_can_fail():
    pytest.importorskip("DracoPy")
    from pmcdt import delaunay

    rng = np.random.default_rng(11)
    small = np.unique(rng.integers(0, 1 << 16, (400, 2)), axis=0)
    _, info = fmt.draco_bytes(small, delaunay(small))
    assert info == {"bits": 16, "lossless": True, "moved": 0}
    # 27-bit coordinates: float32 positions cannot hold them, and the check must say so.
    wide = np.unique(rng.integers(0, 1 << 27, (400, 2)), axis=0)
    _, info = fmt.draco_bytes(wide, delaunay(wide))
    assert info["bits"] == 27 and not info["lossless"] and info["moved"] > 0


# ---------------------------------------------------------------------------- the stream
def test_without_section_cuts_exactly_the_attributes(columbus):
    from sizes import without_section

    from pmcdt import pipeline
    from pmcdt.codec import encode, section_sizes
    from pmcdt.embed import embed

    pm, _ = columbus
    data = encode(embed(pm, pipeline.triangulate(pm)), profile="compact")
    cut = without_section(data, "ATTR")
    assert len(cut) == len(data) - section_sizes(data)["ATTR"]
    import struct

    tags, pos = [], 12
    while pos < len(cut):
        tags.append(cut[pos:pos + 4].decode())
        pos += 12 + struct.unpack_from("<I", cut, pos + 4)[0]
    assert pos == len(cut)
    assert tags == ["HEAD", "NODE", "EDGE", "CONS", "FACE", "END "]
    assert cut[:12] == data[:12] and cut.endswith(data[-16:])
