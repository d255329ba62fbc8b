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

from pmcdt import _core
from pmcdt.codec import decode, encode

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_codec import make_map  # noqa: E402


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
            "edgeIsMap": d.edge_is_map.astype(int).tolist(), "features": d.features,
            "nOriginal": d.n_original}))

    rng = np.random.default_rng(0)
    xy = np.cumsum(rng.integers(-3000, 3000, (500, 2)), axis=0)
    xy -= xy.min(axis=0)
    xy[::50] += rng.integers(0, 2**29, (10, 2))  # some long jumps
    steiner = (rng.random(500) < 0.4).astype(np.uint8)
    edges = np.sort(rng.integers(0, 200, (2000, 2)), axis=1)
    edges = np.unique(edges[edges[:, 0] < edges[:, 1]], axis=0).astype(np.int32)
    bits = (rng.random(len(edges)) < 0.3).astype(np.uint8)
    st200 = (rng.random(200) < 0.5).astype(np.uint8)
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
        "edges": {"hex": _core.encode_edge_bits(edges, bits, st200).hex(),
                  "edges": edges.tolist(), "bits": bits.tolist(), "steiner": st200.tolist()},
        "faces": {"hex": _core.encode_regions(np.asarray(feats, np.int64)).hex(),
                  "features": feats},
    }
    (out / "payloads.json").write_text(json.dumps(payloads))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
