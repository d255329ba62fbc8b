"""Fixtures for the node tests, made by the Python reference encoder at test time.

Usage: python make_fixtures.py OUTDIR.  Writes streams (``*.pmcdt``) with the
reference decoder's view of each (``*.json``), and range-coded payloads made by
the compiled core with the values they encode (``payloads.json``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import pmcdt
from pmcdt import _core
from pmcdt.codec import decode, encode
from pmcdt.pipeline import encode as encode_map

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_codec import make_map  # noqa: E402
from test_format_versions import class_31_payload  # noqa: E402


def hybrid_frame():
    """Thin strips side by side, their long sides with vertices at random heights: many
    segments are not Delaunay edges, so the default encoding sends them as constraints."""
    import geopandas as gpd
    import shapely

    rng = np.random.default_rng(5)
    polys = []
    for i in range(10):
        for j in range(3):
            x0, y0 = i * 2.0, j * 30.0
            left = [(x0, y0 + t) for t in sorted(rng.uniform(1, 29, 3))]
            right = [(x0 + 2, y0 + t) for t in sorted(rng.uniform(1, 29, 3))]
            polys.append(shapely.Polygon([(x0, y0), (x0 + 2, y0), *right, (x0 + 2, y0 + 30),
                                          (x0, y0 + 30), *left[::-1]]))
    return gpd.GeoDataFrame({"name": [f"strip {k}" for k in range(len(polys))]}, geometry=polys)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, seed, n, span, profile in [("small", 1, 40, 60, "compact"),
                                         ("compact", 2, 400, 300, "compact"),
                                         ("paper", 3, 400, 300, "paper"),
                                         ("grid", 4, 500, 16, "compact")]:
        tm = make_map(seed, n=n, span=span)
        data = encode(tm, profile)
        (out / f"{name}.pmcdt").write_bytes(data)
        d = decode(data, _stream_order=True)
        (out / f"{name}.json").write_text(json.dumps({
            "points": d.points.tolist(), "triangles": d.triangles.tolist(),
            "triangleFace": d.triangle_face.tolist(), "edges": d.edges.tolist(),
            "edgeIsMap": d.edge_is_map.astype(int).tolist(), "features": list(d.features),
            "nOriginal": d.n_original}))

    # The default encoding of a real-looking map: explicit constraints, no Steiner point.
    data = encode_map(hybrid_frame(), precision=0.01)
    (out / "hybrid.pmcdt").write_bytes(data)
    d = decode(data, _stream_order=True)
    assert len(d.constraints) > 0 and d.n_original == len(d.points)
    (out / "hybrid.json").write_text(json.dumps({
        "points": d.points.tolist(), "triangles": d.triangles.tolist(),
        "triangleFace": d.triangle_face.tolist(), "edges": d.edges.tolist(),
        "edgeIsMap": d.edge_is_map.astype(int).tolist(), "features": list(d.features),
        "nOriginal": d.n_original}))

    # Compact streams with Steiner points (the default encoding sends none): a conformed map
    # (Steiner points on their segments) and random Steiner points (coded by deltas).
    conformed = encode_map(hybrid_frame(), precision=0.01, budget=None)
    off = encode(make_map(7, n=400, span=300, n_steiner=80), "compact")
    for name, data in (("conformed", conformed), ("steiner", off)):
        d = decode(data, _stream_order=True)
        assert d.is_steiner.sum() > 20, name
        (out / f"{name}.pmcdt").write_bytes(data)
        (out / f"{name}.json").write_text(json.dumps({
            "points": d.points.tolist(), "triangles": d.triangles.tolist(),
            "triangleFace": d.triangle_face.tolist(), "edges": d.edges.tolist(),
            "edgeIsMap": d.edge_is_map.astype(int).tolist(), "features": list(d.features),
            "nOriginal": d.n_original, "steiner": d.is_steiner.astype(int).tolist()}))

    # A rectilinear walk of 500-unit steps: 2.4 codes its nodes in mode 1 (Elias-gamma).
    grid = np.cumsum(np.random.default_rng(4).choice([-1000, -500, 0, 500, 1000], (600, 2)), 0)
    grid = np.ascontiguousarray(grid - grid.min(axis=0), np.int64)
    grid_steiner = np.zeros(len(grid), np.uint8)
    rng = np.random.default_rng(0)
    xy = np.cumsum(rng.integers(-3000, 3000, (500, 2)), axis=0)
    xy -= xy.min(axis=0)
    xy[::50] += rng.integers(0, 2**29, (10, 2))  # some long jumps
    steiner = (rng.random(500) < 0.4).astype(np.uint8)
    edges = np.sort(rng.integers(0, 200, (2000, 2)), axis=1)
    edges = np.unique(edges[edges[:, 0] < edges[:, 1]], axis=0).astype(np.int32)
    bits = (rng.random(len(edges)) < 0.3).astype(np.uint8)
    st200 = (rng.random(200) < 0.5).astype(np.uint8)
    known = (bits.astype(bool) & (rng.random(len(edges)) < 0.5)).astype(np.uint8)
    cpts = np.unique(rng.integers(0, 80, (150, 2)), axis=0)
    rng.shuffle(cpts)
    ctri = pmcdt.delaunay(cpts)
    dt = pmcdt.triangle_edges(ctri, len(cpts))
    # Twin half-edges of the triangles, as the browser's triangulation holds them.
    he = {(int(t[k]), int(t[(k + 1) % 3])): 3 * i + k for i, t in enumerate(ctri) for k in range(3)}
    copp = [he.get((b, a), -1) for (a, b) in sorted(he, key=he.get)]
    dts = {tuple(e) for e in dt.tolist()}
    cons = np.array(sorted((a, b) for a in range(len(cpts)) for b in (a + 1, a + 2, a + 17)
                           if b < len(cpts) and (a, b) not in dts and rng.random() < 0.3),
                    dtype=np.int32)
    feats = []
    seen = 0
    for _ in range(300):  # first-appearance order, with gaps and repeats
        r = rng.random()
        if r < 0.5 or seen == 0:
            feats.append(seen)
            seen += 1
        elif r < 0.7:
            feats.append(-1)
        else:
            feats.append(int(rng.integers(0, seen)))
    payloads = {
        "nodes": {"hex": _core.encode_nodes(np.ascontiguousarray(xy, np.int64), steiner).hex(),
                  "xy": xy.tolist(), "steiner": steiner.tolist()},
        # The same nodes in the Elias-gamma coding of versions up to 2.3, and in 2.4's mode 1.
        "nodes_v2_2": {"hex": _core.encode_nodes(np.ascontiguousarray(xy, np.int64), steiner,
                                                 2).hex()},
        "nodes_grid": {"hex": _core.encode_nodes(grid, grid_steiner).hex(),
                       "xy": grid.tolist(), "steiner": grid_steiner.tolist()},
        "nodes_class_31": {"hex": class_31_payload().hex()},
        "edges": {"hex": _core.encode_edge_bits(edges, bits, st200, known).hex(),
                  "edges": edges.tolist(), "bits": bits.tolist(), "steiner": st200.tolist(),
                  "known": known.tolist()},
        "constraints": {"hex": _core.encode_constraints(cons, dt, len(cpts)).hex(),
                        "n": len(cpts), "tri": ctri.tolist(), "opp": copp,
                        "pairs": np.concatenate([cons[cons[:, 1] == cons[:, 0] + 1],
                                                 cons[cons[:, 1] != cons[:, 0] + 1]]).tolist()},
        "faces": {"hex": _core.encode_regions(np.asarray(feats, np.int64)).hex(),
                  "features": feats},
    }
    (out / "payloads.json").write_text(json.dumps(payloads))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
