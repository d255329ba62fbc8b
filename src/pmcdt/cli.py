"""Command line: ``pmcdt demo`` (more commands follow the codec)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from importlib import resources

import numpy as np

from . import delaunay, delaunay_edges


def _topojson_vertices(path) -> np.ndarray:
    """Distinct grid vertices of a quantized TopoJSON's arcs (delta-decoded)."""
    with open(path, encoding="utf-8") as f:
        topo = json.load(f)
    arcs = [np.cumsum(np.asarray(a, dtype=np.int64), axis=0) for a in topo["arcs"]]
    return np.unique(np.concatenate(arcs), axis=0)


def demo(_args: argparse.Namespace) -> int:
    path = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    pts = _topojson_vertices(path)
    t0 = time.perf_counter()
    tri = delaunay(pts)
    t1 = time.perf_counter()
    edges = delaunay_edges(pts)
    print("pmcdt demo: canonical Delaunay triangulation of the Dutch municipalities' vertices")
    print(f"  vertices:  {len(pts):,}")
    print(f"  triangles: {len(tri):,}")
    print(f"  edges:     {len(edges):,}")
    print(f"  time:      {1000 * (t1 - t0):.1f} ms")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pmcdt", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("demo", help="triangulate the bundled Dutch map and print figures")
    args = parser.parse_args(argv)
    return {"demo": demo}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
