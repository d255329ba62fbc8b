"""Benchmark: the browser decoder's time per map next to delaunator's triangulation.

Run from the repository root with the test environment (``make build``, then ``npm ci`` in
``web/``, and Debian's chromium at /usr/bin/chromium)::

    .venv/bin/python bench/browser.py               # every shared map, writes docs/benchmarks.md
    .venv/bin/python bench/browser.py --runs 3 --no-write

Every shared map of ``tests/test_pipeline.py::MAPS`` goes through the pipeline and is encoded
as `pmcdt.encode` makes it in both profiles (the compact stream with explicit constraints, no
Steiner point; the paper stream conformed), and in the compact profile on the conforming
triangulation (``-compact-conformed``).  A live server (the bundled Dutch map, serving
``/static/pmcdt.js``) gives the page its origin; chromium, driven by Playwright exactly as
``tests/test_viewer.py`` does, fetches each stream (answered from memory by a route handler, so
no server time is measured) and times, with ``performance.now()``, ``decode(arrayBuffer)`` of
the whole stream (container, range decoding, the canonical Delaunay triangulation with exact
predicates, regions, attributes) and ``new Delaunator(coords)`` on the same nodes (a plain,
non-canonical triangulation with floating-point predicates: the lower bound of what computing
the triangulation costs in a browser).  Each figure is the median of ``--runs`` calls after the
first, which warms the JIT; the first stream is decoded as often once more, untimed, before
any is timed.  The decoded triangles are checked against the Python decoder
before a figure is kept.
"""

from __future__ import annotations

import argparse
import base64
import sys
import tempfile
import time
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
    package_version,
    shared_machine_note,
    utc_now,
    write_doc_section,
)

sys.path.insert(0, str(ROOT / "tests"))
import test_adapters as ta  # noqa: E402  (the adapters' page harness: routes, WebGL flags)
import test_viewer as tv  # noqa: E402  (the browser harness of the viewer tests)

from pmcdt.codec import decode  # noqa: E402

SECTION = "browser"
#: Columns of the stage table: the stages `decode(data, {timings})` reports, grouped.
STAGES = {
    "nodes (range decoding)": ["nodes"],
    "Delaunay": ["delaunay"],
    "constraints (decoding, insertion)": ["constraint decoding", "constraint insertion"],
    "edges (walk)": ["edges"],
    "edge bits": ["edge bits"],
    "regions": ["regions"],
    "faces, attributes": ["faces", "attributes"],
    "container, output": ["container", "output"],
}


def chromium_version() -> str:
    import subprocess

    try:
        return subprocess.run([tv.CHROMIUM, "--version"], capture_output=True, text=True,
                              timeout=30).stdout.strip()
    except OSError:
        return "unknown"


FIRST_FRAME_PAGE = """<!doctype html><html><head><meta charset="utf-8">
<style>html, body, #map {margin: 0; width: 100%; height: 100%}</style></head>
<body><div id="map"></div><script type="module">
import * as maplibregl from '/__web/node_modules/maplibre-gl/dist/maplibre-gl.mjs';
import {PmcdtLayer} from '/__web/adapters/maplibre.js';
import {decodeInWorker} from '/__web/pmcdt.js';
const map = new maplibregl.Map({container: 'map', bounds: BOUNDS, fadeDuration: 0,
    style: {version: 8, sources: {}, layers: [{id: 'bg', type: 'background',
        paint: {'background-color': '#ffffff'}}]}});
const idle = () => new Promise((r) => map.once('idle', r));
const median = (t) => [...t].sort((a, b) => a - b)[t.length >> 1];
// From the response's body in hand to the first 'idle' (the frame drawn, nothing pending).
async function pmcdt(url) {
    const layer = new PmcdtLayer({id: 'p', url, bbox: false, edgeColor: null});
    layer.refresh = () => {};  // this run hands it the stream itself
    map.addLayer(layer);
    await idle();
    const buf = await (await fetch(url)).arrayBuffer();
    const t0 = performance.now();
    const m = await decodeInWorker(buf);
    const t1 = performance.now();
    layer.setMap(m);
    const t2 = performance.now();
    await idle();
    const t = performance.now() - t0;
    map.removeLayer('p');
    return {ms: t, decodeMs: t1 - t0, setMapMs: t2 - t1, drawMs: t0 + t - t2,
            triangles: m.triangles.length / 3};
}
async function geojson(url) {
    map.addSource('g', {type: 'geojson', data: {type: 'FeatureCollection', features: []}});
    map.addLayer({id: 'g', type: 'fill', source: 'g', paint: {'fill-color': '#2a7fd4'}});
    await idle();
    const text = await (await fetch(url)).text();
    const t0 = performance.now();
    map.getSource('g').setData(JSON.parse(text));
    await idle();
    const t = performance.now() - t0;
    map.removeLayer('g');
    map.removeSource('g');
    return {ms: t, bytes: text.length};
}
window.run = async (mapUrl, itemsUrl, runs) => {
    await new Promise((r) => (map.loaded() ? r() : map.once('load', r)));
    const p = [], g = [], parts = {decodeMs: [], setMapMs: [], drawMs: []};
    let info = {};
    for (let i = 0; i < runs + 1; i++) {  // alternating; the first of each warms up
        const a = await pmcdt(mapUrl), b = await geojson(itemsUrl);
        if (i === 0) continue;
        p.push(a.ms); g.push(b.ms);
        for (const k of Object.keys(parts)) parts[k].push(a[k]);
        info = {triangles: a.triangles, geojsonBytes: b.bytes};
    }
    return {pmcdtMs: median(p), geojsonMs: median(g), pmcdtAll: p, geojsonAll: g, ...info,
            decodeMs: median(parts.decodeMs), setMapMs: median(parts.setMapMs),
            drawMs: median(parts.drawMs)};
};
window.ready = true;
</script></body></html>"""


def first_frame(runs: int) -> dict:
    """counties-10m, response to first drawn frame: the pmcdt custom layer (decoded in a
    worker, triangles uploaded as they are) against the same features from ``/items`` in a
    MapLibre GeoJSON source (tiled and tessellated by MapLibre), alternating in one page."""
    from live import running
    from playwright.sync_api import sync_playwright

    from pmcdt.server import create_app

    app = create_app([ROOT / "tests" / "data" / "real" / "counties-10m.json"], precompute=False)
    cid = next(k for k in app.state.collections if "counties" in k)
    n = len(app.state.collections[cid])
    html = FIRST_FRAME_PAGE.replace("BOUNDS", "[-125, 24, -66, 50]")
    with running(app) as base, sync_playwright() as pw, \
            tempfile.TemporaryDirectory() as profile:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=tv.CHROMIUM, headless=True, args=ta.WEBGL_ARGS,
            viewport=ta.VIEW)
        try:
            page = ctx.new_page()
            ta.serve_web(page, base, {"page.html": html})
            page.goto(f"{base}/__test/page.html")
            page.wait_for_function("window.ready", timeout=60_000)
            got = page.evaluate("([a, b, r]) => run(a, b, r)",
                                [f"/collections/{cid}/map", f"/collections/{cid}/items?limit={n}",
                                 runs])
        finally:
            ctx.close()
    got["features"] = n
    return got


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="timed calls per map (after a warm-up)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--frame-runs", type=int, default=5,
                    help="alternating first-frame runs of each client (after a warm-up)")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from pmcdt.cli import demo_map_path
    from pmcdt.server import create_app
    from pmcdt.server.viewer import viewer_options

    t_start = time.monotonic()
    load0 = load_average()
    streams = tv.shared_map_streams()
    app = create_app([demo_map_path()], precompute=False, **viewer_options())
    with tv.running(app) as base, sync_playwright() as pw, \
            tempfile.TemporaryDirectory() as profile:
        ctx = tv.launch(pw, Path(profile))
        try:
            # runs + 1 calls: the first one warms the JIT and is dropped below.  The first
            # stream is also decoded as many times before any is timed: measured first with
            # only its own warm-up call, it came out 20-40 % slower than in later positions.
            warm = [("jit-warm-up", streams[0][1])]
            results = tv.browser_decode(ctx, base, warm + streams, runs=args.runs + 1,
                                        drop_first=True)[1:]
        finally:
            ctx.close()
    frame = first_frame(args.frame_runs)
    load1 = load_average()
    rows = []
    for (name, data), got in zip(streams, results):
        if "err" in got:
            raise SystemExit(f"{name}: the browser decoder failed: {got['err']}")
        ref = decode(data, _stream_order=True)
        tri = np.frombuffer(base64.b64decode(got["triangles"]), dtype="<i4")
        faces = np.frombuffer(base64.b64decode(got["faces"]), dtype="<i4")
        if not np.array_equal(tv.canonical(tri, faces),
                              tv.canonical(ref.triangles, ref.triangle_face)):
            raise SystemExit(f"{name}: the browser decoder differs from the Python decoder")
        rows.append([name, f"{got['bytes']:,}", f"{got['nodes']:,}",
                     f"{len(ref.triangles):,}", f"{got['firstMs']:.1f}", f"{got['decodeMs']:.1f}",
                     f"{got['delaunatorMs']:.1f}",
                     f"{got['decodeMs'] / max(got['delaunatorMs'], 1e-3):.1f}"])
        print(f"{name:28s} {got['bytes']:>9,} B {got['nodes']:>7,} nodes  decode "
              f"{got['decodeMs']:7.1f} ms  delaunator {got['delaunatorMs']:6.1f} ms", flush=True)
    peak = max(load0[0], load1[0])
    table = markdown_table(
        ["stream", "bytes", "nodes", "triangles", "first decode ms", "decode ms",
         "delaunator ms", "decode / delaunator"], rows, "lrrrrrrr")
    ratios = [float(r[-1]) for r in rows if r[0].endswith("-compact")]
    stage_table = markdown_table(
        ["stream", "delaunator ms", *STAGES, "sum of the stage medians, ms"],
        [[name, f"{got['delaunatorMs']:.1f}",
          *(f"{sum(got['stages'].get(k, 0.0) for k in keys):.1f}" for keys in STAGES.values()),
          f"{sum(got['stages'].values()):.1f}"]
         for (name, _), got in zip(streams, results) if name.endswith("-compact")],
        "l" + "r" * (len(STAGES) + 2))
    compact = [(name, got) for (name, _), got in zip(streams, results) if name.endswith("-compact")]

    def stage_ratio(keys: list[str]) -> list[float]:
        return [sum(got["stages"].get(k, 0.0) for k in keys) / max(got["delaunatorMs"], 1e-3)
                for _name, got in compact]

    nodes_r, delaunay_r = stage_ratio(["nodes"]), stage_ratio(["delaunay"])
    missed = sum(r > 1.5 for r in ratios)
    frame_table = markdown_table(
        ["client", "response to first frame, ms (median)", "each run, ms"],
        [["pmcdt custom layer (decodeInWorker, triangles uploaded)", f"{frame['pmcdtMs']:.0f}",
          ", ".join(f"{t:.0f}" for t in frame["pmcdtAll"])],
         ["GeoJSON source from /items (MapLibre tiles and tessellates)",
          f"{frame['geojsonMs']:.0f}", ", ".join(f"{t:.0f}" for t in frame["geojsonAll"])]],
        "lrl")
    note = shared_machine_note(peak).replace(
        "; *min s* is the least disturbed figure", "; medians damp that but do not remove it")
    body = f"""## The browser decoder

- Date: {utc_now()}; the run took {time.monotonic() - t_start:.0f} s.
- Machine: {cpu_model()}, {cores()}.
- Load average (1 min): {load0[0]:.2f} at the start, {load1[0]:.2f} at the end.
- Browser: {chromium_version()}, headless, driven by Playwright {package_version('playwright')};
  delaunator 5.1.0 (`web/node_modules`); pmcdt {package_version('pmcdt')} (git {git_revision()}).
- Command: `{command_line()}` (median of {args.runs} calls per stream after a warm-up call).

{note}

*decode ms*: `decode(arrayBuffer)` of `web/pmcdt.js` in the page, the whole stream to the map
with features (its exact canonical Delaunay triangulation included, and for the `-compact`
streams, which `pmcdt.encode` makes by default, the constraints forced into it); *delaunator
ms*: `new Delaunator(coords)` on the same nodes, the plain floating-point triangulation, in the
same page. `-compact-conformed`: the compact profile on the paper's conforming triangulation.
*first decode ms*: the first call on that stream (the JIT already warm from the streams
before it): what a page waits for before its first frame. Each stream's triangles and faces
were checked against the Python decoder. Default (`-compact`) streams: decode / delaunator
from {min(ratios):.1f} to {max(ratios):.1f}.

{table}

Where the time goes, default streams: the median milliseconds of each stage of `decode` in
the same page (`decode(data, {{timings}})`, the runs above; medians of the parts need not add
up to the median of the whole), next to delaunator's whole triangulation of the same nodes:

{stage_table}

Target: decode / delaunator at most 1.5 on every default stream; missed on {missed} of
{len(ratios)} in this run. Two stages alone show why: the exact canonical Delaunay
triangulation costs {min(delaunay_r):.1f}-{max(delaunay_r):.1f}x delaunator's time on the same
nodes (exact predicates behind the float filter, the canonical tie rule, every collinear hull
point kept), and the range decoding of the nodes {min(nodes_r):.1f}-{max(nodes_r):.1f}x. Since
format 2.4 the node coder takes about 15 adaptive decisions per node (a 5-level tree for each
coordinate delta's size class, its sign, one modelled bit below the leading one, the rest as
direct bits in one step; the encoder keeps Elias-gamma where it is more than 1/128 smaller,
on maps of repeated exact steps: columbus, mexicojoin and four synthetic ones) where 2.3's
Elias-gamma coding took one per bit of every delta's length and suffix, 50 to 60 per node on
nybb; `bench/node_coding.py` measures that stage alone
against 2.3's coding of the same nodes. The decisions are still strictly sequential, and the
canonical triangulation alone is about delaunator's time: 1.5 leaves half of delaunator's time
for every other stage together. The other
stages (constraints, the edge walk, edge bits, regions, attributes) are linear passes over
flat typed arrays; the small maps lose most to fixed costs (the attribute table, JIT warm-up
of code paths that a small stream reaches only a few times).

### Response to first drawn frame, MapLibre GL JS, counties-10m

The whole map ({frame['features']:,} features, {frame['triangles']:,} triangles) in one page
of the same chromium, alternating {args.frame_runs} runs of each after a warm-up: from the
response body in hand to MapLibre's next `idle` event (the frame drawn, nothing pending).
pmcdt: `decodeInWorker` (median {frame['decodeMs']:.0f} ms, the transfer back included), then
`PmcdtLayer.setMap` builds and uploads the vertex buffers of the decoded triangles (median
{frame['setMapMs']:.0f} ms), then MapLibre draws the frame (median {frame['drawMs']:.0f} ms to
`idle`); GeoJSON: `JSON.parse` of `/items`
({frame['geojsonBytes']:,} characters) and `setData` on a GeoJSON source with a fill layer
(MapLibre's workers tile it and tessellate with earcut). WebGL runs on SwiftShader
(`--use-angle=swiftshader --enable-unsafe-swiftshader`): headless chromium has no GPU here, so
drawing costs CPU time that a GPU would take. pmcdt / GeoJSON:
{frame['pmcdtMs'] / frame['geojsonMs']:.2f}
(GeoJSON / pmcdt {frame['geojsonMs'] / frame['pmcdtMs']:.1f}x).

{frame_table}
"""
    print(body)
    if not args.no_write:
        print(f"wrote {write_doc_section(SECTION, body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
