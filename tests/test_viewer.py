"""The viewer page in a real browser (Debian's chromium, driven by Playwright).

A uvicorn server runs in a thread on a free port, serving the bundled Dutch
municipalities with the viewer.  The page must load, list the collections,
request and decode the map of its view and draw it without a console error;
hovering a municipality must show its attributes (checked against the Python
decoder's own triangles at many points); dragging and the wheel must lead to
new bbox requests that are drawn; failures must show a message.  The
browser's ``decode`` must equal the Python decoder (same triangles, same face
per triangle) on streams of every shared map, and its decode time is printed
next to delaunator's plain triangulation of the same points.

The browser is /usr/bin/chromium (``make test`` installs it when missing and
root; Playwright's own browser downloads are never used).  Without it the
tests skip, except in CI (``CI`` set), where they fail.
"""

from __future__ import annotations

import base64
import os
import shutil
import socket
import time
import warnings
from pathlib import Path

import httpx
import numpy as np
import pytest
import shapely
from live import free_port, running

from pmcdt.cli import demo_map_path
from pmcdt.codec import decode

ROOT = Path(__file__).resolve().parents[1]
WEB = ROOT / "web"
ARTIFACTS = ROOT / "artifacts"
DATA = ROOT / "tests" / "data"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
COLLECTION = "gm_features"
VIEWPORT = {"width": 1200, "height": 800}


def need_chromium() -> None:
    if not Path(CHROMIUM).is_file():
        msg = f"{CHROMIUM} is missing (make test installs Debian's chromium when root)"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)


def launch(pw, user_data_dir: Path, args: list[str] = CHROMIUM_ARGS, viewport=VIEWPORT):
    """Debian's chromium, headless, with a fresh profile and nothing phoning home."""
    return pw.chromium.launch_persistent_context(
        str(user_data_dir), executable_path=CHROMIUM, headless=True, args=args,
        viewport=viewport)


def chromium_context(profile: Path, **launch_options):
    """A browser context for a module's tests (a generator for a fixture)."""
    need_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        ctx = launch(pw, profile, **launch_options)
        try:
            yield ctx
        finally:
            ctx.close()


# ------------------------------------------------------------------ fixtures

@pytest.fixture(scope="module")
def live():
    """(base URL, app): the bundled Dutch map with the viewer, as ``pmcdt demo`` serves it."""
    from pmcdt.server import create_app
    from pmcdt.server.viewer import viewer_options

    app = create_app([demo_map_path()], precompute=False, **viewer_options())
    with running(app) as url:
        yield url, app


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory.mktemp("chromium-profile"))


class Page:
    """A fresh page with its console errors, page errors and map requests recorded."""

    def __init__(self, ctx, base: str):
        self.page = ctx.new_page()
        self.base = base
        self.console_errors: list[str] = []
        self.map_requests: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.console_errors.append(m.text))
        self.page.on("pageerror", lambda e: self.console_errors.append(f"page error: {e}"))
        self.page.on("request", lambda r: "/map" in r.url and self.map_requests.append(r.url))

    def open(self, fragment: str = COLLECTION, wait: bool = True) -> Page:
        self.page.goto(f"{self.base}/#{fragment}")
        if wait:
            self.wait_streams(1)
        return self

    def streams(self) -> int:
        return self.page.evaluate("window.pmcdtViewer ? pmcdtViewer.state.streams : 0")

    def wait_streams(self, n: int, timeout: float = 30_000) -> None:
        self.page.wait_for_function(f"window.pmcdtViewer && pmcdtViewer.state.streams >= {n}",
                                    timeout=timeout)

    def wait_idle(self, timeout: float = 30_000) -> None:
        """Until no request waits for its debounce or is in flight."""
        self.page.wait_for_function("pmcdtViewer.idle()", timeout=timeout)

    def state(self, expr: str):
        return self.page.evaluate(f"pmcdtViewer.state.{expr}")

    def canvas_digest(self) -> str:
        return self.page.evaluate("document.getElementById('map').toDataURL().slice(-4000)")


@pytest.fixture
def page(browser_context, live):
    p = Page(browser_context, live[0])
    yield p
    p.page.close()


# ------------------------------------------------------------------ serving

def test_static_copy_is_current():
    """The served static files are web/'s page and decoder (installed by the build)."""
    from pmcdt.server.viewer import STATIC_DIR

    assert STATIC_DIR.is_dir(), STATIC_DIR
    names = ["index.html", "viewer.js", "viewer.css", "pmcdt.js",
             *(f"src/{p.name}" for p in sorted((WEB / "src").glob("*.js")))]
    for name in names:
        assert (STATIC_DIR / name).read_bytes() == (WEB / name).read_bytes(), \
            f"{STATIC_DIR / name} is stale: reinstall the package"
    vendored = WEB / "vendor" / "robust-predicates"
    for name in ("orient2d.js", "incircle.js", "util.js", "LICENSE"):
        shipped = STATIC_DIR / "vendor" / "robust-predicates" / name
        assert shipped.is_file(), shipped
        if vendored.is_dir():  # web/vendor exists after npm ci
            assert shipped.read_bytes() == (vendored / name).read_bytes(), shipped


def test_landing_page_is_html_for_browsers_json_for_clients(live):
    base, _app = live
    with httpx.Client(base_url=base, timeout=30) as http:
        html = http.get("/", headers={"Accept": "text/html,application/xhtml+xml,*/*;q=0.8"})
        assert html.status_code == 200
        assert html.headers["content-type"].startswith("text/html")
        assert 'src="static/viewer.js"' in html.text
        assert http.get("/?f=html").headers["content-type"].startswith("text/html")
        for accept in (None, "application/json", "*/*"):
            r = http.get("/", headers={"Accept": accept} if accept else {})
            assert r.headers["content-type"].startswith("application/json"), accept
            assert any(lk["rel"] == "alternate" and lk["type"] == "text/html"
                       for lk in r.json()["links"])
        for path in ("pmcdt.js", "viewer.js", "src/delaunay.js",
                     "vendor/robust-predicates/incircle.js"):
            r = http.get(f"/static/{path}")
            assert r.status_code == 200, path
            assert r.headers["content-type"].startswith("text/javascript"), path
        assert http.get("/static/viewer.css").headers["content-type"].startswith("text/css")
        assert http.get("/static/nothing.js").status_code == 404


def test_demo_serves_the_viewer(tmp_path):
    """``pmcdt demo`` encodes, then serves the Dutch map and prints the viewer's URL."""
    import re
    import subprocess
    import sys

    port = free_port()
    with socket.socket() as taken:  # a port in use: a clear error before any work
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        r = subprocess.run([sys.executable, "-m", "pmcdt", "demo", "--out", str(tmp_path / "x"),
                            "--port", str(taken.getsockname()[1])],
                           capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot serve on" in r.stderr, r
    assert not (tmp_path / "x").exists()
    proc = subprocess.Popen([sys.executable, "-m", "pmcdt", "demo", "--out", str(tmp_path / "d"),
                             "--port", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if "viewer is at" in line:
                break
        m = re.search(r"viewer is at (http://\S+)", "".join(lines))
        assert m, "".join(lines)
        url = m.group(1)
        assert url == f"http://127.0.0.1:{port}/#{COLLECTION}"
        assert (tmp_path / "d" / "nl-compact.pmcdt").is_file()
        t0 = time.monotonic()
        while True:
            try:
                page = httpx.get(url.split("#")[0], headers={"Accept": "text/html"}, timeout=10)
                break
            except httpx.TransportError:
                assert time.monotonic() - t0 < 60, "the demo server did not come up"
                time.sleep(0.2)
        assert page.headers["content-type"].startswith("text/html")
        ids = [c["id"] for c in httpx.get(f"http://127.0.0.1:{port}/collections").json()
               ["collections"]]
        assert COLLECTION in ids
    finally:
        proc.terminate()
        proc.wait(timeout=30)


# ------------------------------------------------------------------ the page

def test_page_draws_the_first_map(page, live):
    page.open()
    p = page.page
    options = p.eval_on_selector_all("#collection option", "os => os.map(o => o.value)")
    assert set(options) == set(live[1].state.collections)
    last = page.state("last")
    assert last["status"] == 200 and last["bytes"] > 1000
    assert last["url"].startswith(f"/collections/{COLLECTION}/map?bbox=")
    counts = page.state("map.d.header.counts")
    assert counts["features"] == len(live[1].state.collections[COLLECTION])
    # The panel shows the byte count and the decode time of that stream.
    stats = p.inner_text("#stats")
    assert f"{last['bytes']:,} B" in stats
    assert f"{last['decodeMs']:.1f} ms" in stats
    # Something was drawn: the canvas is not blank.
    blank = p.evaluate("""() => { const c = document.getElementById('map');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let painted = 0; for (let i = 3; i < d.length; i += 4) painted += d[i] > 0;
        return painted / (d.length / 4); }""")
    assert blank > 0.2, f"only {blank:.0%} of the canvas painted"
    assert p.is_hidden("#message")
    assert page.console_errors == []
    ARTIFACTS.mkdir(exist_ok=True)
    p.screenshot(path=str(ARTIFACTS / "viewer.png"))


def _interior_point(geom) -> tuple[float, float, float]:
    """The centre of the largest inscribed circle of a polygon, and its radius (CRS units)."""
    line = shapely.maximum_inscribed_circle(geom, tolerance=1e-6)
    (x, y), (bx, by) = shapely.get_coordinates(line)
    return float(x), float(y), float(np.hypot(bx - x, by - y))


def test_hover_shows_the_municipality(page, live):
    page.open()
    p = page.page
    c = live[1].state.collections[COLLECTION]
    codes = c.columns["code"]
    k = int(np.flatnonzero(codes == "GM0363")[0])  # Amsterdam
    x, y, _r = _interior_point(c.geoms84[k])
    cx, cy = p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})")
    p.mouse.move(cx, cy)
    p.wait_for_selector("#tooltip", state="visible", timeout=5000)
    tip = p.inner_text("#tooltip")
    assert "GM0363" in tip and f"feature {c.ids[k]}" in tip, tip
    assert "GM0363" in p.inner_text("#feature")
    # A few more, spread over the country, through the mouse too.
    for k in range(0, len(c), 37):
        x, y, r = _interior_point(c.geoms84[k])
        cx, cy = p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})")
        if abs(p.evaluate(f"pmcdtViewer.crsToClient({x}, {y + r})")[1] - cy) < 3:
            continue  # too small on screen to aim at
        p.mouse.move(cx, cy)
        assert codes[k] in p.inner_text("#tooltip"), (k, codes[k])
    assert page.console_errors == []


def test_hit_test_matches_the_python_decoder(page, live):
    """At 400 random screen points, the feature found equals the Python decoder's triangle's."""
    page.open()
    p = page.page
    data = httpx.get(live[0] + page.state("last.url"), timeout=60).content
    ref = decode(data, _stream_order=True)
    rect = p.evaluate("(() => { const r = document.getElementById('map')"
                      ".getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()")
    rng = np.random.default_rng(5)
    pts = np.column_stack([rect[0] + rng.uniform(0, rect[2], 400),
                           rect[1] + rng.uniform(0, rect[3], 400)])
    got = p.evaluate("pts => pts.map(([x, y]) => [pmcdtViewer.clientToCrs(x, y), "
                     "pmcdtViewer.featureAt(x, y)])", pts.tolist())
    P = ref.points.astype(np.float64)
    tri = P[ref.triangles]
    o, s = np.asarray(ref.grid.origin, dtype=float), np.asarray(ref.grid.scale, dtype=float)
    hits = 0
    for (X, Y), hit in got:
        g = (np.array([X, Y]) - o) / s
        a, b, cc = tri[:, 0], tri[:, 1], tri[:, 2]

        def side(u, v, g=g):
            return (v[:, 0] - u[:, 0]) * (g[1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (g[0] - u[:, 0])

        d = np.stack([side(a, b), side(b, cc), side(cc, a)])
        inside = np.flatnonzero((d >= 0).all(axis=0))
        strict = np.flatnonzero((d > 1e-6).all(axis=0))
        if len(inside) and not len(strict):
            continue  # on an edge, within float rounding: either side is right
        want = None if not len(inside) or ref.triangle_face[inside[0]] < 0 else \
            ref.features[ref.triangle_face[inside[0]]]["id"]
        assert hit["id"] == want, ((X, Y), hit, want)
        hits += want is not None
    assert hits > 100  # most of the view is land: the test looked at features


def test_zoom_and_pan_request_new_maps(page):
    page.open()
    p = page.page
    whole = page.state("last.bbox")
    n0, r0, digest0 = page.streams(), len(page.map_requests), page.canvas_digest()
    box = p.locator("#map").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    # Zoom in around the centre: a smaller bbox, fetched and drawn.
    p.mouse.move(cx, cy)
    for _ in range(3):
        p.mouse.wheel(0, -300)
    page.wait_streams(n0 + 1)
    # Under load a late stream of the first view can arrive first: wait for the zoomed one.
    p.wait_for_function("w => { const b = pmcdtViewer.state.last.bbox;"
                        " return b[2] - b[0] < 0.5 * w; }", arg=whole[2] - whole[0],
                        timeout=30_000)
    page.wait_idle()
    assert len(page.map_requests) > r0 and "bbox=" in page.map_requests[-1]
    zoomed = page.state("last.bbox")
    assert zoomed[2] - zoomed[0] < 0.5 * (whole[2] - whole[0]), (whole, zoomed)
    assert page.state("map.d.header.counts.features") < 352  # clipped, not the whole country
    digest1 = page.canvas_digest()
    assert digest1 != digest0
    # Drag left and down by (200, 100) px: the view moves east and north.
    n1 = page.streams()
    p.mouse.down()
    for k in range(1, 11):
        p.mouse.move(cx - 20 * k, cy + 10 * k)
    p.mouse.up()
    page.wait_streams(n1 + 1)
    page.wait_idle()
    panned = page.state("last.bbox")
    assert panned[0] > zoomed[0] and panned[2] > zoomed[2], (zoomed, panned)
    assert panned[1] > zoomed[1] and panned[3] > zoomed[3], (zoomed, panned)
    ppu, kx = page.state("view.ppu"), page.state("view.kx")
    assert panned[0] - zoomed[0] == pytest.approx(200 / (ppu * kx), rel=0.02)
    assert page.canvas_digest() != digest1
    ARTIFACTS.mkdir(exist_ok=True)
    p.screenshot(path=str(ARTIFACTS / "viewer-zoomed.png"))
    assert page.console_errors == []


def test_errors_are_shown(browser_context, live):
    def fresh() -> Page:
        return Page(browser_context, live[0])

    # A server error body is shown, not a blank page.
    page = fresh()
    p = page.page
    p.route("**/map?*", lambda route: route.fulfill(
        status=500, content_type="application/json",
        body='{"code": "ServerError", "description": "disk on fire"}'))
    page.open(wait=False)
    p.wait_for_selector("#message.error", timeout=15_000)
    assert "500" in p.inner_text("#message") and "disk on fire" in p.inner_text("#message")
    p.close()
    # A corrupt stream: the decoder's StreamError, naming the section.
    stream = httpx.get(live[0] + f"/collections/{COLLECTION}/map", timeout=60).content
    bad = bytearray(stream)
    bad[len(bad) // 2] ^= 0x55
    page = fresh()
    p = page.page
    p.route("**/map?*", lambda route: route.fulfill(
        status=200, content_type="application/vnd.pmcdt", body=bytes(bad)))
    page.open(wait=False)
    p.wait_for_selector("#message.error", timeout=15_000)
    msg = p.inner_text("#message")
    assert "rejected the stream" in msg and "pmcdt stream, section" in msg, msg
    p.close()
    # An unknown collection in the URL, then a known one through the hash.
    page = fresh()
    p = page.page
    page.open("no-such-collection", wait=False)
    p.wait_for_selector("#message.error", timeout=15_000)
    assert "no-such-collection" in p.inner_text("#message")
    p.evaluate(f"location.hash = '#{COLLECTION}'")
    page.wait_streams(1)
    assert p.is_hidden("#message")
    p.close()


@pytest.fixture(scope="module")
def live_utm(tmp_path_factory):
    """A projected source: the Virginia counties reprojected to UTM 17N (GeoPackage)."""
    import geopandas as gpd

    from pmcdt.server import create_app
    from pmcdt.server.viewer import viewer_options

    path = tmp_path_factory.mktemp("utm") / "virginia_utm.gpkg"
    gdf = gpd.read_file(DATA / "real" / "virginia" / "virginia.shp").to_crs(32617)
    gdf.to_file(path, layer="virginia_utm", driver="GPKG")
    app = create_app([path], precompute=False, **viewer_options())
    with running(app) as url:
        yield url, app


def test_projected_collection(browser_context, live_utm):
    """Stream in UTM metres, bbox requests in CRS84: hover and zoomed views still cover."""
    page = Page(browser_context, live_utm[0])
    p = page.page
    try:
        page.open("virginia_utm")
        assert page.state("mode") == "projected"
        c = live_utm[1].state.collections["virginia_utm"]
        o, sc = np.asarray(c.grid_origin), np.asarray(c.grid_scale)
        names = c.columns["NAME"]
        for k in range(0, len(c), 17):
            utm = shapely.transform(c.geoms_grid[k], lambda xy: xy * sc + o)
            x, y, r = _interior_point(utm)
            cx, cy = p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})")
            if abs(p.evaluate(f"pmcdtViewer.crsToClient({x}, {y + r})")[1] - cy) < 3:
                continue
            p.mouse.move(cx, cy)
            assert str(names[k]) in p.inner_text("#tooltip"), (k, names[k])
        land = shapely.union_all(shapely.transform(c.geoms_grid, lambda xy: xy * sc + o))
        # Zoom in deep at the middle of the state: every answer covers the view
        # (the bbox is sent in CRS84, estimated from the view in UTM).
        x, y, _r = _interior_point(shapely.transform(c.geoms_grid[len(c) // 2],
                                                     lambda xy: xy * sc + o))
        cx, cy = p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})")
        p.mouse.move(cx, cy)
        for step in range(4):
            n = page.streams()
            for _ in range(3):
                p.mouse.wheel(0, -250)
            page.wait_streams(n + 1)
            page.wait_idle()
            # The bounds of the land in the view: the stream must reach them.
            view = shapely.box(*p.evaluate("pmcdtViewer.viewBbox()")).intersection(land).bounds
            got = page.state("map.crsBounds")
            assert "bbox=" in page.state("last.url")
            tol = 2 * float(sc.max())  # rounding to the grid
            assert got[0] <= view[0] + tol and got[1] <= view[1] + tol, (step, view, got)
            assert got[2] >= view[2] - tol and got[3] >= view[3] - tol, (step, view, got)
        assert page.state("map.d.header.counts.features") < len(c)
        assert page.console_errors == []
    finally:
        p.close()


# ------------------------------------------------------------------ the decoder

def shared_map_streams(variants=("compact", "paper", "compact-conformed")
                       ) -> list[tuple[str, bytes]]:
    """(name, stream) of every shared map of test_pipeline.MAPS.

    ``compact`` and ``paper`` are what `pmcdt.encode` makes (budget "auto": the
    compact stream sends non-Delaunay segments as constraints, the paper one conforms
    them); ``compact-conformed`` is the compact profile on the conforming triangulation.
    """
    from test_pipeline import MAPS

    from pmcdt.codec import encode
    from pmcdt.embed import embed
    from pmcdt.pipeline import planar_map_of, resolve_budget, triangulate

    out = []
    for path, opts in MAPS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pm = planar_map_of(DATA / path, on_error="warn", **opts)
        for variant in variants:
            profile = variant.split("-")[0]
            budget = None if variant.endswith("conformed") else resolve_budget("auto", profile)
            tm = embed(pm, triangulate(pm, budget=budget))
            out.append((f"{Path(path).stem}-{variant}", encode(tm, profile)))
    return out


@pytest.fixture(scope="module")
def shared_streams() -> list[tuple[str, bytes]]:
    return shared_map_streams()


def canonical(triangles: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Rows (a, b, c, face), each triangle rotated to start at its smallest node, sorted."""
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    r = np.argmin(t, axis=1)
    idx = (r[:, None] + np.arange(3)[None, :]) % 3
    rows = np.column_stack([np.take_along_axis(t, idx, axis=1), np.asarray(faces)])
    return rows[np.lexsort(rows.T[::-1])]


BROWSER_DECODE = """async ({names, runs, drop}) => {
    const {decode} = await import('/static/pmcdt.js');
    const b64 = (a) => { const u = new Uint8Array(a.buffer, a.byteOffset, a.byteLength);
        let s = ''; for (let i = 0; i < u.length; i += 0x8000)
            s += String.fromCharCode.apply(null, u.subarray(i, i + 0x8000));
        return btoa(s); };
    const median = (t) => t.slice(drop).sort((a, b) => a - b)[(t.length - drop) >> 1];
    const out = [];
    for (const name of names) {
        const buf = await (await fetch('/__test_streams/' + name)).arrayBuffer();
        let d, err = null;
        const times = [], dl = [], runsStages = [];
        let dlTriangles = 0, first = 0;
        try {
            const t00 = performance.now();
            d = await decode(buf);
            first = performance.now() - t00;
            const n = d.points.length / 2, coords = new Float64Array(2 * n);
            for (let i = 0; i < 2 * n; i++) coords[i] = d.points[i];
            // Alternating, so that a change of the machine's load falls on both alike.
            for (let r = 0; r < runs; r++) {
                const timings = {};  // ms per stage
                runsStages.push(timings);
                const t0 = performance.now();
                d = await decode(buf, {timings});
                times.push(performance.now() - t0);
                const t1 = performance.now(), t = new Delaunator(coords);
                dl.push(performance.now() - t1);
                dlTriangles = t.triangles.length / 3;
            }
        } catch (e) { err = `${e.name}: ${e.message}`; }
        if (err) { out.push({name, err}); continue; }
        const stages = {};  // the median of each stage
        for (const k of Object.keys(runsStages[0])) stages[k] = median(runsStages.map((t) => t[k]));
        out.push({name, bytes: buf.byteLength, nodes: d.points.length / 2,
                  triangles: b64(d.triangles), faces: b64(d.triangleFace),
                  decodeMs: median(times), firstMs: first, delaunatorMs: median(dl),
                  dlTriangles, stages});
    }
    return out;
}"""


def browser_decode(ctx, base: str, streams: list[tuple[str, bytes]], runs: int,
                   drop_first: bool = False) -> list[dict]:
    """Decode the streams in a page of the live server; times are medians of ``runs``.

    Each stream is fetched from a route handler (no server time), decoded once, then
    ``runs`` times alternating with a delaunator triangulation of the same points;
    ``drop_first`` leaves the first (JIT warm-up) call of each out.  ``stages``: the median
    milliseconds of each stage of the decode (``decode(data, {timings})``).
    Triangles and faces come back base64-encoded (little-endian int32).
    """
    delaunator = WEB / "node_modules" / "delaunator" / "delaunator.min.js"
    if not delaunator.is_file():
        import subprocess

        assert shutil.which("npm"), "npm is needed for web/node_modules (delaunator)"
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=WEB, check=True,
                       capture_output=True, timeout=600)
    by_name = dict(streams)
    page = ctx.new_page()
    try:
        page.route("**/__test_streams/*", lambda route: route.fulfill(
            status=200, content_type="application/vnd.pmcdt",
            body=by_name[route.request.url.rsplit("/", 1)[1]]))
        page.goto(f"{base}/static/viewer.css")  # same origin, no viewer running
        page.add_script_tag(path=str(delaunator))
        return page.evaluate(BROWSER_DECODE, {"names": list(by_name), "runs": runs,
                                              "drop": int(drop_first)})
    finally:
        page.close()


def test_browser_decode_equals_python_decoder_on_every_shared_map(browser_context, live,
                                                                  shared_streams):
    results = browser_decode(browser_context, live[0], shared_streams, runs=3)
    assert [r["name"] for r in results] == [n for n, _ in shared_streams]
    print("\nbrowser decode (median of 3) vs delaunator on the same points, in chromium:")
    for (name, data), got in zip(shared_streams, results):
        assert "err" not in got, got
        ref = decode(data, _stream_order=True)
        tri = np.frombuffer(base64.b64decode(got["triangles"]), dtype="<i4")
        faces = np.frombuffer(base64.b64decode(got["faces"]), dtype="<i4")
        assert got["nodes"] == len(ref.points), name
        have, want = canonical(tri, faces), canonical(ref.triangles, ref.triangle_face)
        assert len(np.unique(have[:, :3], axis=0)) == len(have), f"{name}: repeated triangles"
        assert have.shape == want.shape and (have == want).all(), name
        print(f"  {name:28s} {got['bytes']:>8,} B {got['nodes']:>7,} nodes "
              f"decode {got['decodeMs']:7.1f} ms  delaunator {got['delaunatorMs']:6.1f} ms")


def _solid_png(rgb: tuple[int, int, int], side: int = 256) -> bytes:
    """A solid-colour RGB PNG (the basemap tiles of the test)."""
    import struct
    import zlib

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    raw = b"".join(b"\0" + bytes(rgb) * side for _ in range(side))
    header = struct.pack(">IIBBBBB", side, side, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))
            + chunk(b"IEND", b""))


def test_web_mercator_and_basemap(browser_context, live):
    """Lon/lat maps are drawn in Web Mercator, over the basemap tiles of a user-given URL."""
    import re

    page = Page(browser_context, live[0])
    p = page.page
    tiles: list[tuple[int, int, int]] = []
    sea = (40, 90, 200)

    def tile(route):
        m = re.search(r"/tiles/(\d+)/(\d+)/(\d+)\.png$", route.request.url)
        tiles.append(tuple(int(v) for v in m.groups()))
        route.fulfill(status=200, content_type="image/png", body=_solid_png(sea))

    try:
        p.route(re.compile(r"/tiles/\d+/\d+/\d+\.png$"), tile)
        p.goto(f"{live[0]}/#{COLLECTION}&basemap=/tiles/{{z}}/{{x}}/{{y}}.png")
        page.wait_streams(1)
        page.wait_idle()
        assert page.state("mode") == "lonlat"
        # Mercator: north-south distances on screen grow as 1 / cos(latitude).
        lon = 5.0
        ys = [p.evaluate(f"pmcdtViewer.crsToClient({lon}, {lat})")[1] for lat in (51, 52, 53)]
        xs = [p.evaluate(f"pmcdtViewer.crsToClient({x}, 52)")[0] for x in (4.0, 5.0)]
        merc = np.log(np.tan(np.pi / 4 + np.radians([51, 52, 53]) / 2))
        want = (merc[1] - merc[0]) / (merc[2] - merc[1])
        assert (ys[0] - ys[1]) / (ys[1] - ys[2]) == pytest.approx(want, rel=1e-6)
        want = (merc[2] - merc[0]) / np.radians(1)  # x: 1 degree of longitude
        assert (ys[0] - ys[2]) / (xs[1] - xs[0]) == pytest.approx(want, rel=1e-6)
        # The tiles of the view were asked for, at a zoom where they are about 256 px wide.
        p.wait_for_function("pmcdtViewer.state.tiles.size > 0 && "
                            "[...pmcdtViewer.state.tiles.values()].every((i) => i.complete)",
                            timeout=15_000)
        p.wait_for_timeout(200)
        assert tiles and len({z for z, _, _ in tiles}) == 1
        z = tiles[0][0]
        ppu = page.state("view.ppu")
        assert 128 <= ppu * 360 / 2 ** z <= 512
        pixel = """([x, y]) => { const c = document.getElementById('map'), r = devicePixelRatio,
            b = c.getBoundingClientRect();
            return Array.from(c.getContext('2d').getImageData(Math.round((x - b.left) * r),
                Math.round((y - b.top) * r), 1, 1).data.slice(0, 3)); }"""
        at_sea = p.evaluate(pixel, p.evaluate("pmcdtViewer.crsToClient(3.6, 53.2)"))  # North Sea
        assert np.abs(np.subtract(at_sea, sea)).max() <= 2, at_sea
        c = live[1].state.collections[COLLECTION]
        k = int(np.flatnonzero(c.columns["code"] == "GM0363")[0])  # Amsterdam
        x, y, _r = _interior_point(c.geoms84[k])
        on_land = p.evaluate(pixel, p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})"))
        assert np.abs(np.subtract(on_land, sea)).max() > 30, on_land  # the face covers the tile
        assert page.console_errors == []
    finally:
        p.close()
