"""Load benchmark of the map server: pmcdt serve vs pygeoapi on us-atlas counties.

Both servers run as subprocesses on loopback with one worker each and serve
counties-10m.  Clients keep ``C`` HTTP/1.1 keep-alive connections busy for a
bounded time, each request a random square bbox of 1-10 degrees inside the
conterminous US (the same seeded sequence for every server), and record
throughput, p50/p99 latency, errors (non-200 answers, resets, timeouts) and
the server's resident memory.  The load generator is a minimal asyncio HTTP
client (a few microseconds per request), so that on a 2-core machine it takes
as little CPU from the server as possible.

Workloads:

- ``items``: ``/collections/counties/items?bbox=...&limit=100`` (GeoJSON), on
  both servers;
- ``map``: ``/collections/counties/map?bbox=...`` (pmcdt), random boxes, so
  nearly every request is a cache miss that clips, triangulates and encodes;
- ``map-cached``: the same route on 16 fixed boxes (warm cache);
- the whole map: pmcdt stream (cached) vs GeoJSON of every feature.

Usage::

    .venv/bin/python bench/load.py                       # full run, ~3 min
    .venv/bin/python bench/load.py --duration 5 --no-write
    .venv/bin/python bench/load.py --connections 8,32 --no-pygeoapi
"""

from __future__ import annotations

import argparse
import asyncio
import os
import random
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    DATA,
    command_line,
    cores,
    cpu_model,
    git_revision,
    load_average,
    markdown_table,
    package_version,
    total_memory,
    utc_now,
    write_doc_section,
)

COUNTIES = DATA / "real" / "counties-10m.json"
#: Where the random boxes go: the conterminous US.
AREA = (-125.0, 25.0, -67.0, 49.0)
HOST = "127.0.0.1"


# --------------------------------------------------------------------------- HTTP client

class Stats:
    def __init__(self) -> None:
        self.lat: list[float] = []
        self.errors = 0
        self.status: dict[int, int] = {}
        self.retry_after: dict[int, int] = {}  # answers with a Retry-After header, by status
        self.bytes = 0


async def _read_response(reader: asyncio.StreamReader) -> tuple[int, int, bool, bool]:
    """(status, body bytes, keep-alive, Retry-After present) of one HTTP/1.1 response."""
    line = await reader.readline()
    if not line:
        raise ConnectionError("connection closed")
    status = int(line.split()[1])
    length, chunked, close, retry = None, False, False, False
    while True:
        h = await reader.readline()
        if h in (b"\r\n", b"\n", b""):
            break
        k, _, v = h.decode("latin-1").partition(":")
        k, v = k.strip().lower(), v.strip().lower()
        if k == "content-length":
            length = int(v)
        elif k == "transfer-encoding" and "chunked" in v:
            chunked = True
        elif k == "connection" and v == "close":
            close = True
        elif k == "retry-after":
            retry = True
    n = 0
    if chunked:
        while True:
            size = int((await reader.readline()).split(b";")[0], 16)
            if size == 0:
                await reader.readline()
                break
            n += len(await reader.readexactly(size))
            await reader.readline()
    elif length is not None:
        n = len(await reader.readexactly(length)) if length else 0
    elif status not in (204, 304):
        n = len(await reader.read())
        close = True
    return status, n, not close, retry


async def _worker(port: int, paths, stop_at: float, stats: Stats, timeout: float) -> None:
    reader = writer = None
    while time.perf_counter() < stop_at:
        if writer is None:
            try:
                reader, writer = await asyncio.open_connection(HOST, port)
            except OSError:
                stats.errors += 1
                await asyncio.sleep(0.05)
                continue
        path = next(paths)
        t0 = time.perf_counter()
        writer.write(f"GET {path} HTTP/1.1\r\nHost: {HOST}:{port}\r\n"
                     "Accept: application/geo+json, application/json, */*\r\n\r\n".encode())
        try:
            status, n, keep, retry = await asyncio.wait_for(_read_response(reader), timeout)
        except (OSError, ConnectionError, asyncio.IncompleteReadError, asyncio.TimeoutError,
                ValueError, IndexError):
            stats.errors += 1
            writer.close()
            reader = writer = None
            continue
        dt = time.perf_counter() - t0
        stats.status[status] = stats.status.get(status, 0) + 1
        if retry:
            stats.retry_after[status] = stats.retry_after.get(status, 0) + 1
        stats.bytes += n
        if status in (200, 204, 304):  # 204: no feature in the bbox, a valid answer
            stats.lat.append(dt)
        else:
            stats.errors += 1
        if not keep:
            writer.close()
            reader = writer = None
    if writer is not None:
        writer.close()


def run_load(port: int, make_path, connections: int, duration: float,
             timeout: float = 30.0) -> Stats:
    stats = Stats()

    async def main():
        stop_at = time.perf_counter() + duration
        gens = [make_path(k) for k in range(connections)]
        await asyncio.gather(*(_worker(port, g, stop_at, stats, timeout) for g in gens))

    t0 = time.perf_counter()
    asyncio.run(main())
    stats.elapsed = time.perf_counter() - t0  # type: ignore[attr-defined]
    return stats


def random_boxes(seed: int):
    """Square boxes of 1-10 degrees, centred uniformly in AREA (clipped to it)."""
    rng = random.Random(seed)
    while True:
        s = rng.uniform(1.0, 10.0)
        cx, cy = rng.uniform(AREA[0], AREA[2]), rng.uniform(AREA[1], AREA[3])
        yield (round(max(cx - s / 2, -180), 4), round(max(cy - s / 2, -90), 4),
               round(min(cx + s / 2, 180), 4), round(min(cy + s / 2, 90), 4))


def items_paths(prefix: str, seed: int):
    def make(k: int):
        for b in random_boxes(seed * 1000 + k):
            yield f"{prefix}/collections/counties/items?bbox={','.join(map(str, b))}&limit=100"
    return make


def map_paths(seed: int, fixed: int | None = None):
    def make(k: int):
        boxes = random_boxes(seed * 1000 + k)
        if fixed:
            pool = [next(random_boxes(seed + j)) for j in range(fixed)]
            rng = random.Random(k)
            while True:
                b = rng.choice(pool)
                yield f"/collections/counties/map?bbox={','.join(map(str, b))}"
        for b in boxes:
            yield f"/collections/counties/map?bbox={','.join(map(str, b))}"
    return make


# --------------------------------------------------------------------------- servers

def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def rss_mib(pid: int) -> tuple[float, float]:
    """(current, peak) resident memory of a process in MiB."""
    out = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    out[line.split(":")[0]] = int(line.split()[1]) / 1024
    except OSError:
        pass
    return out.get("VmRSS", float("nan")), out.get("VmHWM", float("nan"))


def wait_http(port: int, path: str, timeout: float = 120.0) -> None:
    import httpx

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            if httpx.get(f"http://{HOST}:{port}{path}", timeout=60).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise RuntimeError(f"server on port {port} did not answer {path}")


class Proc:
    def __init__(self, args, env=None, cwd=None, log: Path | None = None):
        self.log = open(log or os.devnull, "w")
        self.p = subprocess.Popen(args, env=env, cwd=cwd, stdout=self.log,
                                  stderr=subprocess.STDOUT)

    def stop(self) -> None:
        self.p.terminate()
        try:
            self.p.wait(10)
        except subprocess.TimeoutExpired:
            self.p.kill()
        self.log.close()


def start_pmcdt(port: int, tmp: Path) -> Proc:
    return Proc([sys.executable, "-m", "pmcdt", "serve", str(COUNTIES), "--port", str(port)],
                log=tmp / "pmcdt.log")


PYGEOAPI_CONFIG = """\
server:
  bind: {{host: 127.0.0.1, port: {port}}}
  url: http://127.0.0.1:{port}
  mimetype: application/json; charset=UTF-8
  encoding: utf-8
  language: en-US
  limits: {{default_items: 10, max_items: 10000}}
  map:
    url: "https://tile.openstreetmap.org/{{z}}/{{x}}/{{y}}.png"
    attribution: OSM
logging: {{level: ERROR}}
metadata:
  identification:
    title: counties
    description: us-atlas counties
    keywords: [counties]
    keywords_type: theme
    terms_of_service: none
    url: http://example.org
  license: {{name: CC0, url: http://example.org}}
  provider: {{name: bench, url: http://example.org}}
  contact: {{name: bench, position: bench, address: none, city: none, stateorprovince: none,
            postalcode: none, country: none, phone: none, fax: none, email: none,
            url: http://example.org, hours: none, instructions: none, role: pointOfContact}}
resources:
  counties:
    type: collection
    title: counties
    description: us-atlas counties-10m
    keywords: [counties]
    extents:
      spatial: {{bbox: [-180, -90, 180, 90], crs: http://www.opengis.net/def/crs/OGC/1.3/CRS84}}
    providers:
      - type: feature
        name: GeoJSON
        data: {data}
        id_field: id
"""


def start_pygeoapi(port: int, tmp: Path) -> Proc:
    """pygeoapi's Starlette app under uvicorn (one worker), GeoJSON provider."""
    import pyogrio

    data = tmp / "counties.geojson"
    gdf = pyogrio.read_dataframe(COUNTIES, layer="counties")
    pyogrio.write_dataframe(gdf, data, driver="GeoJSON")
    cfg = tmp / "pygeoapi.yml"
    cfg.write_text(PYGEOAPI_CONFIG.format(port=port, data=data))
    api = tmp / "pygeoapi-openapi.yml"
    env = dict(os.environ, PYGEOAPI_CONFIG=str(cfg), PYGEOAPI_OPENAPI=str(api))
    bindir = Path(sys.executable).parent
    r = subprocess.run([str(bindir / "pygeoapi"), "openapi", "generate", str(cfg),
                        "--output-file", str(api)], env=env, capture_output=True, text=True)
    if r.returncode:
        raise OSError(f"pygeoapi openapi generate failed: {r.stderr.strip()[-300:]}")
    return Proc([sys.executable, "-m", "uvicorn", "pygeoapi.starlette_app:APP", "--host", HOST,
                 "--port", str(port), "--workers", "1", "--log-level", "warning"],
                env=env, log=tmp / "pygeoapi.log")


# --------------------------------------------------------------------------- measurement

def timed_get(url: str, n: int, headers=None) -> tuple[float, int, int]:
    """(median ms, body bytes, status) of n sequential GETs."""
    import httpx

    times, size, status = [], 0, 0
    with httpx.Client(timeout=120) as c:
        for _ in range(n):
            t0 = time.perf_counter()
            r = c.get(url, headers=headers)
            times.append(time.perf_counter() - t0)
            size, status = len(r.content), r.status_code
    return float(np.median(times)) * 1000, size, status


def row(server: str, workload: str, conns: int, s: Stats, pid: int) -> list[str]:
    n = len(s.lat)
    lat = np.asarray(s.lat) * 1000 if n else np.array([float("nan")])
    total = n + s.errors
    rss, peak = rss_mib(pid)
    return [server, workload, str(conns), f"{n / s.elapsed:,.1f}",  # type: ignore[attr-defined]
            f"{np.percentile(lat, 50):,.1f}", f"{np.percentile(lat, 99):,.1f}",
            f"{s.errors:,} / {total:,}" + (f" ({100 * s.errors / total:.0f} %)" if s.errors
                                           else ""),
            f"{s.bytes / max(total, 1) / 1024:,.0f}", f"{rss:,.0f} / {peak:,.0f}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=15.0, help="seconds per load run")
    ap.add_argument("--connections", default="8,32", help="comma-separated connection counts")
    ap.add_argument("--no-pygeoapi", action="store_true", help="skip the pygeoapi anchor")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    conns = [int(c) for c in args.connections.split(",")]
    if not COUNTIES.exists():
        print(f"{COUNTIES} is missing", file=sys.stderr)
        return 2
    rows: list[list[str]] = []
    notes: list[str] = []
    whole: list[list[str]] = []
    peak_load = load_average()[0]
    tmp = Path(tempfile.mkdtemp(prefix="pmcdt-load-"))

    port = free_port()
    t0 = time.perf_counter()
    srv = start_pmcdt(port, tmp)
    try:
        wait_http(port, "/collections")
        startup = time.perf_counter() - t0
        wait_http(port, "/collections/counties/map")  # the precomputed whole map
        ms, size, _ = timed_get(f"http://{HOST}:{port}/collections/counties/map", 20)
        r304 = timed_get(f"http://{HOST}:{port}/collections/counties/map", 1)
        import httpx

        etag = httpx.get(f"http://{HOST}:{port}/collections/counties/map").headers["etag"]
        ms304, _, st304 = timed_get(f"http://{HOST}:{port}/collections/counties/map", 20,
                                    {"If-None-Match": etag})
        gms, gsize, _ = timed_get(f"http://{HOST}:{port}/collections/counties/items?limit=10000",
                                  5)
        whole += [["pmcdt", "pmcdt stream, cached (`/map`)", f"{size:,}", f"{ms:.1f}"],
                  ["pmcdt", f"revalidation, If-None-Match -> {st304}", "0", f"{ms304:.1f}"],
                  ["pmcdt", "GeoJSON, every feature (`/items?limit=10000`)", f"{gsize:,}",
                   f"{gms:.1f}"]]
        del r304
        notes.append(f"pmcdt server up in {startup:.1f} s (load, index, serialize); whole "
                     "maps encoded in the background after that.")
        for c in conns:
            s = run_load(port, items_paths("", 1), c, args.duration)
            rows.append(row("pmcdt", "items, limit=100", c, s, srv.p.pid))
            peak_load = max(peak_load, load_average()[0])
            print(rows[-1], flush=True)
        s = run_load(port, map_paths(2), conns[0], args.duration)
        rows.append(row("pmcdt", "map, random bbox (encode)", conns[0], s, srv.p.pid))
        print(rows[-1], flush=True)
        s = run_load(port, map_paths(3, fixed=16), conns[-1], args.duration)
        rows.append(row("pmcdt", "map, 16 fixed bboxes (cached)", conns[-1], s, srv.p.pid))
        print(rows[-1], flush=True)
        peak_load = max(peak_load, load_average()[0])
    finally:
        srv.stop()

    if args.no_pygeoapi:
        notes.append("pygeoapi not run (--no-pygeoapi).")
    elif package_version("pygeoapi") == "not installed":
        notes.append("pygeoapi is not installed (`pip install pygeoapi`): no anchor in this run.")
    else:
        port = free_port()
        try:
            pg = start_pygeoapi(port, tmp)
        except (subprocess.CalledProcessError, OSError) as e:
            pg = None
            notes.append(f"pygeoapi failed to start: {e}")
        if pg is not None:
            try:
                wait_http(port, "/collections/counties/items?limit=1")
                gms, gsize, _ = timed_get(
                    f"http://{HOST}:{port}/collections/counties/items?limit=10000&f=json", 3)
                whole.append(["pygeoapi", "GeoJSON, every feature (`/items?limit=10000`)",
                              f"{gsize:,}", f"{gms:.1f}"])
                for c in conns:
                    s = run_load(port, items_paths("", 1), c, args.duration, timeout=60)
                    rows.append(row("pygeoapi", "items, limit=100", c, s, pg.p.pid))
                    peak_load = max(peak_load, load_average()[0])
                    print(rows[-1], flush=True)
            finally:
                pg.stop()
        notes.append(f"pygeoapi {package_version('pygeoapi')} runs its Starlette app under "
                     "uvicorn with the GeoJSON provider: its GeoPackage provider needs "
                     "SQLite extension loading (mod_spatialite), which this Python build lacks, "
                     "and its OGR provider needs GDAL's own Python bindings (not on PyPI as a "
                     "wheel); the issue's 35-43 requests/s were measured with GeoPackage.")

    body = [
        "## Map server under load",
        "",
        f"{utc_now()}, {cpu_model()}, {cores()}, {total_memory()}; pmcdt {git_revision()}, "
        f"uvicorn {package_version('uvicorn')}, starlette {package_version('starlette')}. "
        f"Command: `{command_line()}`.",
        "",
        f"us-atlas counties-10m (3,231 features), one server process each, loopback, "
        f"{args.duration:g} s per run; each request a random square bbox of 1-10 degrees in "
        "the conterminous US (same seeded sequence on both servers). *errors*: non-200 "
        "answers, resets and timeouts (30 s; 60 s for pygeoapi). *KiB/req*: mean body. "
        "*RSS*: the server's resident memory after the run / its peak (MiB).",
        "",
        markdown_table(["server", "workload", "conns", "req/s", "p50 ms", "p99 ms", "errors",
                        "KiB/req", "RSS MiB"], rows, "llrrrrrrr"),
        "",
        "The whole counties map, one request at a time (median):",
        "",
        markdown_table(["server", "answer", "bytes", "ms"], whole, "llrr"),
        "",
        *[f"- {n}" for n in notes],
    ]
    if peak_load > 1.5:
        body += ["", f"**Shared-machine run:** the 1-minute load average reached "
                 f"{peak_load:.2f} on {os.cpu_count()} CPUs (the server and the load generator "
                 "keep about 1.5 busy): other processes competed for the cores, so the "
                 "throughputs are low and the latencies high, for both servers."]
    text = "\n".join(body)
    print(text)
    if not args.no_write:
        print(f"wrote {write_doc_section('load', text)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
