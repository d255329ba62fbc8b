"""Benchmark: the NODE coding of format 2.4 against 2.3's, per shared map.

Run from the repository root with the test environment (``make build``)::

    .venv/bin/python bench/node_coding.py               # writes docs/benchmarks.md
    .venv/bin/python bench/node_coding.py --no-write --runs 5

Every map of ``tests/test_pipeline.py::MAPS`` is encoded as `pmcdt.encode` makes it by default
(compact, budget "auto") and on its conforming triangulation (``-conformed``, Steiner points
coded on their segments).  The stream's NODE payload (2.4: by size class, or Elias-gamma when
that is more than 1/128 smaller) is set beside the same nodes coded as versions 2.0-2.3 coded
them (Elias-gamma throughout, `encode_nodes(..., minor=2)`), every other section being the same.
Both payloads are checked to decode to the same nodes, then node.js times
``decodeNodesCompact`` on each, alternately (bench/node_coding.mjs: the least of at least
``--runs`` warmed-up decodes, the least disturbed on a shared machine).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from _common import (
    ROOT,
    command_line,
    cores,
    cpu_model,
    git_revision,
    load_average,
    markdown_table,
    shared_machine_note,
    utc_now,
    write_doc_section,
)

from pmcdt import _core
from pmcdt.codec import container, encode
from pmcdt.codec.stream import read_header
from pmcdt.embed import embed
from pmcdt.pipeline import planar_map_of, resolve_budget, triangulate

sys.path.insert(0, str(ROOT / "tests"))
from test_pipeline import DATA, MAPS  # noqa: E402

SECTION = "node-coding"


def node_payloads(data: bytes) -> tuple[bytes, bytes, int]:
    """(2.4 NODE, the same nodes as 2.3 coded them, node count) of a compact stream."""
    s = container.unpack(data)
    n = read_header(s["HEAD"])["counts"]["nodes"]
    P, st = _core.decode_nodes(s["NODE"], n, container.VERSION[1])
    old = _core.encode_nodes(P, st, 2)
    P2, st2 = _core.decode_nodes(old, n, 2)
    if not (np.array_equal(P, P2) and np.array_equal(st, st2)):
        raise SystemExit("the two codings decode to different nodes")
    return s["NODE"], old, n


def core_ms(fn, *args) -> float:
    """Least of five timed calls (milliseconds)."""
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t)
    return 1e3 * best


def core_times(data: bytes, new: bytes, old: bytes, n: int) -> list[float]:
    """The compiled core's NODE encode (2.3, 2.4: both codings tried) and decode times."""
    s = container.unpack(data)
    P, st = _core.decode_nodes(s["NODE"], n, container.VERSION[1])
    return [core_ms(_core.encode_nodes, P, st, 2), core_ms(_core.encode_nodes, P, st, 4),
            core_ms(_core.decode_nodes, old, n, 2), core_ms(_core.decode_nodes, new, n, 4)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15, help="timed decodes per payload (at least)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()
    load0 = load_average()
    found, files = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for path, opts in MAPS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                pm = planar_map_of(DATA / path, on_error="warn", **opts)
            for variant, budget in (("", resolve_budget("auto", "compact")), ("-conformed", None)):
                name = f"{Path(path).stem}{variant}"
                data = encode(embed(pm, triangulate(pm, budget=budget)), "compact")
                new, old, n = node_payloads(data)
                found.append((name, n, new, old, len(data), core_times(data, new, old, n)))
                for minor, payload in ((container.VERSION[1], new), (2, old)):
                    s = container.unpack(data)
                    s["NODE"] = payload
                    f = Path(tmp) / f"{name}.{minor}.pmcdt"
                    f.write_bytes(container.pack({t: v for t, v in s.items() if t != "END "},
                                                 (2, minor)))
                    files.append(str(f))
                print(name, flush=True)
        times = json.loads(subprocess.run(
            ["node", str(ROOT / "bench" / "node_coding.mjs"), str(args.runs), *files],
            check=True, capture_output=True, text=True).stdout)
    rows, totals = [], [0, 0]
    for k, (name, n, new, old, size, core) in enumerate(found):
        t_new, t_old = times[2 * k], times[2 * k + 1]
        totals[0] += len(new)
        totals[1] += len(old)
        rows.append([name, f"{n:,}", f"{len(old):,}", f"{len(new):,}",
                     f"{100 * (len(new) / len(old) - 1):+.2f} %",
                     f"{100 * (len(new) - len(old)) / size:+.2f} %",
                     "gamma" if new[1] >> 7 else "classes", f"{t_old:.2f}", f"{t_new:.2f}",
                     f"{t_old / max(t_new, 1e-6):.2f}", f"{1e6 * t_new / n:.0f}",
                     *(f"{t:.2f}" for t in core)])
    load1 = load_average()
    table = markdown_table(
        ["map", "nodes", "NODE 2.3 bytes", "NODE 2.4 bytes", "NODE change", "stream change",
         "2.4 mode", "2.3 decode ms", "2.4 decode ms", "speed-up", "2.4 ns per node",
         "core encode ms 2.3", "core encode ms 2.4", "core decode ms 2.3", "core decode ms 2.4"],
        rows, "lrrrrrlrrrrrrrr")
    body = f"""## NODE coding: version 2.4 against 2.3

`{command_line()}` — {utc_now()}, git {git_revision()}, {cpu_model()} ({cores()}), node
{subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()};
load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end.
{shared_machine_note(max(load0[0], load1[0]))}

Each map's default stream (and its conformed one) with its NODE payload as 2.4 codes it
against the same nodes coded as 2.3 did; everything else in the stream is the same. Decode
times are node.js minima of `decodeNodesCompact` alone, warmed up, the two payloads of a map
timed alternately in one process; *core*: the compiled core's `encode_nodes` (2.4 codes both
ways and keeps one) and `decode_nodes` (the Python decoder's), the least of five calls. All
NODE payloads together: {totals[1]:,} bytes in 2.3, {totals[0]:,} in 2.4
({100 * (totals[0] / totals[1] - 1):+.2f} %).

{table}
"""
    print(body)
    if not args.no_write:
        write_doc_section(SECTION, body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
