"""Cheap requests behind encodes: the latency of ``/collections`` and of one feature while
fresh-bbox map requests (every one a cache miss: clip, triangulate, encode) keep the server
busy, with the encodes in worker processes (``pmcdt serve``'s default) and in threads of the
server process (``--workers 0``), side by side in one run.

Usage::

    .venv/bin/python bench/mixed.py                 # 15 s per run, writes docs/benchmarks.md
    .venv/bin/python bench/mixed.py --duration 5 --no-write
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import load  # noqa: E402
from _common import (  # noqa: E402
    command_line,
    cores,
    git_revision,
    load_average,
    markdown_table,
    utc_now,
    write_doc_section,
)

CHEAP = ["/collections", "/collections/counties/items/01001"]
COUNTIES = load.COUNTIES


def cheap_paths(k: int):
    while True:
        yield from CHEAP


def run(workers: int, duration: float, encoders: int, tmp: Path
        ) -> tuple[load.Stats, load.Stats]:
    """(cheap, encode) statistics of one server with `workers` encode processes."""
    port = load.free_port()
    proc = load.Proc([sys.executable, "-m", "pmcdt", "serve", str(COUNTIES), "--port",
                      str(port), "--workers", str(workers)], log=tmp / f"serve-{workers}.log")
    try:
        load.wait_http(port, "/collections")
        cheap, enc = load.Stats(), load.Stats()

        async def main():
            stop_at = time.perf_counter() + duration
            maps = load.map_paths(7)
            jobs = [load._worker(port, maps(k), stop_at, enc, 60.0) for k in range(encoders)]
            jobs.append(load._worker(port, cheap_paths(0), stop_at, cheap, 60.0))
            await asyncio.gather(*jobs)

        asyncio.run(main())
        return cheap, enc
    finally:
        proc.stop()


def ms(v: float) -> str:
    return f"{1000 * v:,.0f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=15.0, help="seconds per run")
    ap.add_argument("--encoders", type=int, default=8, help="connections asking for maps")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    rows = []
    load0 = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (2, 0):
            cheap, enc = run(workers, args.duration, args.encoders, Path(tmp))
            lat = np.asarray(cheap.lat)
            busy = enc.status.get(503, 0)
            rows.append([f"{workers} processes" if workers else "threads (--workers 0)",
                         f"{len(lat):,}", ms(np.percentile(lat, 50)), ms(np.percentile(lat, 99)),
                         ms(lat.max()), f"{len(enc.lat) / args.duration:,.1f}", f"{busy:,}",
                         f"{cheap.errors + enc.errors - busy:,}"])
    table = markdown_table(["encodes in", "cheap requests", "p50 ms", "p99 ms", "max ms",
                            "encodes/s", "503s", "other errors"], rows, "lrrrrrrr")
    body = ("## Cheap requests behind encodes: worker processes against threads\n\n"
            f"{args.encoders} connections ask for fresh-bbox maps of us-atlas counties-10m "
            f"(`/collections/counties/map`, random 1-10 degree boxes: every one encoded), one "
            f"more alternates `/collections` and one feature; {args.duration:g} s per server, "
            f"{cores()}, load average {load0[0]:.1f} before the run (the machine was shared: "
            f"other engineers' test runs were going on).\n\n{table}\n\n"
            f"`{command_line()}` at {git_revision()}, {utc_now()}.")
    print(body)
    if not args.no_write:
        print(f"wrote {write_doc_section('mixed', body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
