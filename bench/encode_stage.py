"""The encode stage alone: CPU seconds of `embed` + `codec.encode` (with its self-check) of one
map, the least of three runs in one process, and the stream's size and hash.

Read and triangulation are done once, before the timing.  Run it with two installs of pmcdt on
``PYTHONPATH`` one after the other, alternating, to compare them side by side (CPU time is less
disturbed by a loaded machine than wall time)::

    python bench/encode_stage.py bench/.cache/voronoi-100000.gpkg
    python bench/encode_stage.py bench/.cache/world-atlas/countries-10m.json --layer countries
"""

from __future__ import annotations

import argparse
import hashlib
import time
import warnings

import pmcdt
from pmcdt.codec import encode
from pmcdt.embed import embed
from pmcdt.pipeline import planar_map_of, triangulate


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path")
    ap.add_argument("--layer", default=None)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = planar_map_of(args.path, **({"layer": args.layer} if args.layer else {}))
    cf = triangulate(pm, budget=0)
    cpu, wall = [], []
    for _ in range(args.runs):
        t0, w0 = time.process_time(), time.perf_counter()
        data = encode(embed(pm, cf))
        cpu.append(time.process_time() - t0)
        wall.append(time.perf_counter() - w0)
    print(f"{pmcdt.__file__}: {args.path}: cpu {min(cpu):.2f} s, wall {min(wall):.2f} s, "
          f"{len(data):,} bytes, sha256 {hashlib.sha256(data).hexdigest()[:16]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
