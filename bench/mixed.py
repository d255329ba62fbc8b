"""Cheap requests behind encodes: the latency of ``/collections`` and of one feature while
fresh-bbox map requests (every one a cache miss: clip, triangulate, encode) keep the server
busy, with the encodes in worker processes (``pmcdt serve``'s default) and in threads of the
server process (``--workers 0``), side by side in one run.

``--many``: instead, 64 connections whose every request is a fresh-bbox map with probability
2 % or 30 % and a cheap request otherwise (the default server, 30 s each): the cheap requests'
p50/p99, the 5xx answers by status (503 with Retry-After apart from 500), the resident
memory of the server and its workers.

Usage::

    .venv/bin/python bench/mixed.py                 # 15 s per run, writes docs/benchmarks.md
    .venv/bin/python bench/mixed.py --duration 5 --no-write
    .venv/bin/python bench/mixed.py --many          # 64 connections, 30 s per share
"""

from __future__ import annotations

import argparse
import asyncio
import random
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


class Split:
    """One connection's statistics by kind of request: `load._worker` counts each answer
    into whatever `kind` the connection's last path was."""

    def __init__(self, by: dict[str, load.Stats]) -> None:
        self.by, self.kind = by, "cheap"

    def __getattr__(self, name):
        return getattr(self.by[self.__dict__["kind"]], name)

    def __setattr__(self, name, value):
        if name in ("by", "kind"):
            object.__setattr__(self, name, value)
        else:
            setattr(self.by[self.kind], name, value)


def shared_paths(split: Split, share: float, k: int):
    """Fresh-bbox maps with probability `share`, else the cheap requests in turn."""
    rng, fresh, cheap = random.Random(k), load.map_paths(11)(k), cheap_paths(k)
    while True:
        split.kind = "fresh" if rng.random() < share else "cheap"
        yield next(fresh if split.kind == "fresh" else cheap)


def tree_rss_mib(pid: int) -> tuple[float, float]:
    """(current, peak) resident memory of a process and its children, summed, in MiB."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            kids = [int(c) for c in f.read().split()]
    except OSError:
        kids = []
    own = load.rss_mib(pid)
    rest = [tree_rss_mib(c) for c in kids]
    return own[0] + sum(r[0] for r in rest), own[1] + sum(r[1] for r in rest)


def run_many(share: float, duration: float, connections: int, tmp: Path) -> list[str]:
    """One row: `connections` connections, fresh maps with probability `share`."""
    port = load.free_port()
    proc = load.Proc([sys.executable, "-m", "pmcdt", "serve", str(COUNTIES), "--port",
                      str(port)], log=tmp / f"serve-many-{share}.log")
    try:
        load.wait_http(port, "/collections")
        by = {"cheap": load.Stats(), "fresh": load.Stats()}

        async def main():
            stop_at = time.perf_counter() + duration
            jobs = []
            for k in range(connections):
                split = Split(by)
                jobs.append(load._worker(port, shared_paths(split, share, k), stop_at, split, 60.0))
            await asyncio.gather(*jobs)

        asyncio.run(main())
        rss = tree_rss_mib(proc.p.pid)
    finally:
        proc.stop()
    lat = np.asarray(by["cheap"].lat)
    status, retry = {}, {}
    for st in by.values():
        for code, n in st.status.items():
            status[code] = status.get(code, 0) + n
        for code, n in st.retry_after.items():
            retry[code] = retry.get(code, 0) + n
    five = sum(n for code, n in status.items() if code >= 500)
    busy, failed = status.get(503, 0), status.get(500, 0)
    other = sum(st.errors for st in by.values()) - five
    return [f"{share:.0%}", f"{len(lat):,}", ms(np.percentile(lat, 50)),
            ms(np.percentile(lat, 99)), f"{len(by['fresh'].lat) / duration:,.1f}",
            f"{busy:,} ({retry.get(503, 0):,})", f"{failed:,}", f"{five - busy - failed:,}",
            f"{other:,}", f"{rss[0]:,.0f} / {rss[1]:,.0f}"]


def many(args) -> str:
    rows = []
    load0 = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        for share in (0.02, 0.30):
            rows.append(run_many(share, args.duration, args.connections, Path(tmp)))
    table = markdown_table(["fresh maps", "cheap requests", "p50 ms", "p99 ms", "encodes/s",
                            "503 (Retry-After)", "500", "other 5xx", "other errors",
                            "RSS MiB"], rows, "lrrrrrrrrr")
    return ("## Many connections: cheap requests among fresh maps\n\n"
            f"{args.connections} keep-alive connections to `pmcdt serve` (its default: one "
            f"encode process per CPU) on us-atlas counties-10m, {args.duration:g} s per row; "
            "each request is a fresh-bbox map (`/collections/counties/map`, a random 1-10 "
            "degree box: clipped, triangulated and encoded) with the probability of the first "
            "column, else a cheap request (`/collections` and one feature in turn). *503*: "
            "the encode queue was full (in brackets: how many of them carried Retry-After); "
            "*500*: server errors; *other 5xx*: 501-599 but 503; *other "
            "errors*: resets, timeouts (60 s), 4xx; *RSS*: the server and its worker "
            "processes summed (forked, so shared pages count in each), after the run / the "
            f"sum of their peaks. {cores()}, load average {load0[0]:.1f} before the run (the "
            "machine was shared: other engineers' work was running, so latencies are high)."
            f"\n\n{table}\n\n"
            f"`{command_line()}` at {git_revision()}, {utc_now()}.")


def ms(v: float) -> str:
    return f"{1000 * v:,.0f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, help="seconds per run (default 15; --many: 30)")
    ap.add_argument("--encoders", type=int, default=8, help="connections asking for maps")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--many", action="store_true",
                    help="64 connections, 2 %% and 30 %% fresh maps (default 30 s each)")
    ap.add_argument("--connections", type=int, default=64, help="with --many")
    args = ap.parse_args(argv)
    args.duration = args.duration or (30.0 if args.many else 15.0)
    if args.many:
        body = many(args)
        print(body)
        if not args.no_write:
            print(f"wrote {write_doc_section('many', body)}")
        return 0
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
