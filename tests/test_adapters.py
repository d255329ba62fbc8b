"""The web-map adapters in a real browser (Debian's chromium, WebGL on SwiftShader).

A live server serves the bundled Dutch municipalities; the test pages, the adapters
(web/adapters/), the decoder and the map libraries (web/node_modules: maplibre-gl, ol, leaflet,
deck.gl) are served from the working tree by a route handler on the same origin, so nothing
comes from the internet.  For each adapter: the map is drawn (the pixel at the centre of the largest
inscribed circle of several municipalities has the municipality's colour), picking at that
pixel returns the municipality's id, and a pan leads to a new bbox stream that is drawn.
The worker decode must equal the main-thread decode, array for array.
"""

from __future__ import annotations

import json
import mimetypes

import numpy as np
import pytest
import test_viewer
from test_viewer import CHROMIUM_ARGS, COLLECTION, WEB, _interior_point, chromium_context

# MapLibre needs WebGL: headless chromium has no GPU here, SwiftShader renders instead.
WEBGL_ARGS = [a for a in CHROMIUM_ARGS if a != "--disable-gpu"] + [
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]
VIEW = {"width": 900, "height": 700}
NL_BOUNDS = [3.3, 50.7, 7.3, 53.6]

MAPLIBRE_PAGE = """<!doctype html><html><head><meta charset="utf-8">
<link rel="stylesheet" href="/__web/node_modules/maplibre-gl/dist/maplibre-gl.css">
<style>html, body, #map {margin: 0; width: 100%; height: 100%}</style></head>
<body><div id="map"></div><script type="module">
import * as maplibregl from '/__web/node_modules/maplibre-gl/dist/maplibre-gl.mjs';
import {PmcdtLayer, addPmcdtProtocol, followView} from '/__web/adapters/maplibre.js';
import {featureRgb} from '/__web/src/geometry.js';
const mode = new URLSearchParams(location.search).get('mode');
const map = new maplibregl.Map({container: 'map', bounds: BOUNDS, fadeDuration: 0,
    canvasContextAttributes: {preserveDrawingBuffer: true, antialias: false},
    style: {version: 8, sources: {}, layers: [{id: 'bg', type: 'background',
        paint: {'background-color': '#ffffff'}}]}});
window.test = {map, featureRgb, ready: false, streams: () => 0,
    lonLatToPixel: (lon, lat) => { const p = map.project([lon, lat]); return [p.x, p.y]; }};
map.on('load', () => {
    if (mode === 'layer') {
        const layer = new PmcdtLayer({id: 'nl', url: '/collections/COLLECTION/map'});
        map.addLayer(layer);
        Object.assign(window.test, {layer, streams: () => layer.stats.streams,
            pick: (x, y) => layer.pick([x, y]), colour: (id) => featureRgb(id)});
    } else {
        addPmcdtProtocol(maplibregl);
        let loaded = 0;
        map.addSource('nl', {type: 'geojson', data: {type: 'FeatureCollection', features: []}});
        map.addLayer({id: 'nl-fill', type: 'fill', source: 'nl', paint: {'fill-color': '#2a7fd4'}});
        map.on('sourcedata', (e) => {
            if (e.sourceId === 'nl' && e.isSourceLoaded && e.sourceDataType !== 'metadata') {
                loaded++;
            }
        });
        followView(map, 'nl', '/collections/COLLECTION/map');
        Object.assign(window.test, {streams: () => loaded, colour: () => [42, 127, 212],
            pick: (x, y) => { const f = map.queryRenderedFeatures([x, y], {layers: ['nl-fill']})[0];
                return f ? {id: f.id ?? f.properties.id, properties: f.properties} : null; }});
    }
    window.test.ready = true;
});
window.test.pixel = (x, y) => {
    const c = map.getCanvas(), r = devicePixelRatio, s = document.createElement('canvas');
    s.width = s.height = 1;
    const g = s.getContext('2d');
    g.drawImage(c, Math.round(x * r), Math.round(y * r), 1, 1, 0, 0, 1, 1);
    return Array.from(g.getImageData(0, 0, 1, 1).data.slice(0, 3));
};
</script></body></html>"""


def serve_web(page, base: str, pages: dict[str, str]) -> list[str]:
    """Routes /__web/* to web/ and /__test/* to the given pages; returns the map requests seen."""
    requests: list[str] = []
    page.on("request", lambda r: "/collections/" in r.url and "/map" in r.url
            and requests.append(r.url))

    def web_file(route):
        rel = route.request.url.split("/__web/", 1)[1].split("?")[0]
        path = (WEB / rel).resolve()
        if WEB.resolve() not in path.parents or not path.is_file():
            return route.fulfill(status=404, body="not found")
        kind = "text/javascript" if path.suffix in (".js", ".mjs") else \
            mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        route.fulfill(status=200, content_type=kind, body=path.read_bytes())

    page.route("**/__web/**", web_file)
    page.route("**/__test/*", lambda route: route.fulfill(
        status=200, content_type="text/html",
        body=pages[route.request.url.rsplit("/", 1)[1].split("?")[0]]))
    return requests


live = test_viewer.live  # the viewer tests' server (the bundled Dutch map), as a fixture here


@pytest.fixture(scope="module")
def gl_context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory.mktemp("chromium-gl"), args=WEBGL_ARGS,
                                viewport=VIEW)


def municipalities(app, step: int = 29) -> list[tuple[object, str, float, float, float]]:
    """(id, code, lon, lat, radius) of every step-th municipality's largest inscribed circle."""
    c = app.state.collections[COLLECTION]
    out = []
    for k in range(0, len(c), step):
        x, y, r = _interior_point(c.geoms84[k])
        out.append((c.ids[k], str(c.columns["code"][k]), x, y, r))
    return out


def check_drawn_and_picked(page, app, colour_of, project: str = "test.lonLatToPixel") -> int:
    """Pixels and picks at the interior points big enough on screen; returns how many.

    ``project`` names the page's function from lon/lat to pixels ([x, y]).
    """
    checked = 0
    for fid, code, x, y, r in municipalities(app):
        px, py = page.evaluate(f"{project}({x}, {y})")
        edge = page.evaluate(f"{project}({x}, {y + r})")[1]
        if abs(edge - py) < 6 or not (0 <= px < VIEW["width"] and 0 <= py < VIEW["height"]):
            continue  # too small on screen, or outside the view
        got = page.evaluate(f"test.pixel({px}, {py})")
        want = colour_of(fid)
        assert np.abs(np.subtract(got, want)).max() <= 3, (code, got, want)
        hit = page.evaluate(f"test.pick({px}, {py})")
        assert hit is not None and (hit["id"] == fid or hit["properties"].get("code") == code), \
            (code, fid, hit)
        checked += 1
    return checked


def open_page(ctx, base, html: str, query: str):
    page = ctx.new_page()
    errors: list[str] = []
    page.on("console", lambda m: m.type == "error" and errors.append(m.text))
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    requests = serve_web(page, base, {"page.html": html})
    page.goto(f"{base}/__test/page.html?{query}")
    page.wait_for_function("window.test && test.ready", timeout=60_000)
    return page, requests, errors


def maplibre_page(mode: str) -> str:
    return MAPLIBRE_PAGE.replace("BOUNDS", json.dumps(NL_BOUNDS)).replace("COLLECTION", COLLECTION)


@pytest.mark.parametrize("mode", ["layer", "protocol"])
def test_maplibre(gl_context, live, mode):
    base, app = live
    page, requests, errors = open_page(gl_context, base, maplibre_page(mode), f"mode={mode}")
    try:
        page.wait_for_function("test.streams() >= 1", timeout=60_000)
        page.wait_for_function("test.map.loaded() && !test.map.isMoving()", timeout=60_000)
        page.wait_for_timeout(300)
        assert requests and "bbox=" in requests[0]

        def colour(fid):
            return page.evaluate(f"test.colour({json.dumps(fid)})")

        assert check_drawn_and_picked(page, app, colour) >= 5
        # A pan: a new bbox, fetched and drawn.
        n, r = page.evaluate("test.streams()"), len(requests)
        page.evaluate("test.map.panBy([250, -150], {duration: 0})")
        page.wait_for_function(f"test.streams() > {n}", timeout=60_000)
        assert len(requests) > r and requests[-1] != requests[r - 1] and "bbox=" in requests[-1]
        page.wait_for_timeout(300)
        assert check_drawn_and_picked(page, app, colour) >= 3
        assert errors == []
    finally:
        page.close()


WORKER_PAGE = """<!doctype html><html><head><meta charset="utf-8"></head><body>
<script type="module">
import {decode, decodeInWorker, StreamError} from '/__web/pmcdt.js';
window.test = {ready: true, run: async (url) => {
    const buf = await (await fetch(url)).arrayBuffer();
    const main = await decode(buf);
    const copy = buf.slice(0);
    const inWorker = await decodeInWorker(copy);
    const diffs = [];
    for (const [k, v] of Object.entries(main)) {
        const w = inWorker[k];
        if (ArrayBuffer.isView(v)) {
            if (!ArrayBuffer.isView(w) || w.constructor !== v.constructor || w.length !== v.length
                || v.some((x, i) => x !== w[i])) diffs.push(k);
        } else if (JSON.stringify(v) !== JSON.stringify(w)) diffs.push(k);
    }
    const bad = new Uint8Array(buf.slice(0));
    bad[bad.length >> 1] ^= 0x55;
    let error = null, mainError = null;
    try { await decode(bad); } catch (e) { mainError = e.message; }
    try { await decodeInWorker(bad.buffer); } catch (e) {
        error = {isStreamError: e instanceof StreamError, section: e.section, message: e.message};
    }
    return {keys: Object.keys(main).length, diffs, detached: copy.byteLength, error, mainError,
            triangles: inWorker.triangles.length / 3};
}};
</script></body></html>"""


def test_worker_decode_equals_main_thread(gl_context, live):
    base, _app = live
    page, _requests, errors = open_page(gl_context, base, WORKER_PAGE, "")
    try:
        for url in (f"/collections/{COLLECTION}/map",
                    f"/collections/{COLLECTION}/map?bbox=4.5,52,5.5,52.6"):
            got = page.evaluate(f"test.run({json.dumps(url)})")
            assert got["diffs"] == [] and got["keys"] >= 15 and got["triangles"] > 100, got
            assert got["detached"] == 0  # the buffer was transferred, not copied
            assert got["error"]["isStreamError"], got
            assert got["error"]["message"] == got["mainError"], got
        assert errors == []
    finally:
        page.close()


OPENLAYERS_PAGE = """<!doctype html><html><head><meta charset="utf-8">
<link rel="stylesheet" href="/__web/node_modules/ol/ol.css">
<script type="importmap">{"imports": {"ol/": "/__web/node_modules/ol/",
    "rbush": "/__web/node_modules/rbush/index.js",
    "quickselect": "/__web/node_modules/quickselect/index.js",
    "earcut": "/__web/node_modules/earcut/src/earcut.js"}}</script>
<style>html, body, #map {margin: 0; width: 100%; height: 100%}</style></head>
<body><div id="map"></div><script type="module">
import Map from 'ol/Map.js';
import View from 'ol/View.js';
import VectorLayer from 'ol/layer/Vector.js';
import VectorSource from 'ol/source/Vector.js';
import {bbox} from 'ol/loadingstrategy.js';
import {fromLonLat, toLonLat} from 'ol/proj.js';
import {Fill, Style} from 'ol/style.js';
import {PmcdtFormat, bboxUrl, featureColor, ID_PROPERTY} from '/__web/adapters/openlayers.js';
import {featureRgb} from '/__web/src/geometry.js';
let streams = 0;
const source = new VectorSource({format: new PmcdtFormat(),
    url: bboxUrl('/collections/COLLECTION/map'), strategy: bbox});
source.on('featuresloadend', () => streams++);
const styles = {};
const layer = new VectorLayer({source, style: (f) => {
    const c = featureColor(f);
    return styles[c] ??= new Style({fill: new Fill({color: c})});
}});
const map = new Map({target: 'map', layers: [layer], view: new View({center: [0, 0], zoom: 2})});
map.getView().fit([...fromLonLat(BOUNDS.slice(0, 2)), ...fromLonLat(BOUNDS.slice(2))]);
window.test = {ready: true, map, streams: () => streams, colour: (id) => featureRgb(id),
    project: (lon, lat) => map.getPixelFromCoordinate(fromLonLat([lon, lat])),
    pick: (x, y) => { const f = map.forEachFeatureAtPixel([x, y], (f) => f);
        return f ? {id: f.get(ID_PROPERTY), properties: {code: f.get('code')}} : null; },
    pixel: (x, y) => { const c = document.querySelector('#map canvas'), r = devicePixelRatio;
        const d = c.getContext('2d').getImageData(Math.round(x * r), Math.round(y * r), 1, 1).data;
        return Array.from(d.slice(0, 3)); },
    pan: (dx, dy) => { const v = map.getView(), p = map.getPixelFromCoordinate(v.getCenter());
        v.setCenter(map.getCoordinateFromPixel([p[0] + dx, p[1] + dy])); }};
</script></body></html>"""


def test_openlayers(gl_context, live):
    base, app = live
    html = OPENLAYERS_PAGE.replace("BOUNDS", json.dumps(NL_BOUNDS))
    html = html.replace("COLLECTION", COLLECTION)
    page, requests, errors = open_page(gl_context, base, html, "")
    try:
        page.wait_for_function("test.streams() >= 1", timeout=60_000)
        page.wait_for_timeout(500)
        assert requests and "bbox=" in requests[0]

        def colour(fid):
            return page.evaluate(f"test.colour({json.dumps(fid)})")

        assert check_drawn_and_picked(page, app, colour, project="test.project") >= 5
        n, r = page.evaluate("test.streams()"), len(requests)
        page.evaluate("test.pan(250, -150)")
        page.wait_for_function(f"test.streams() > {n}", timeout=60_000)
        assert len(requests) > r and "bbox=" in requests[-1]
        page.wait_for_timeout(500)
        assert check_drawn_and_picked(page, app, colour, project="test.project") >= 3
        assert errors == []
    finally:
        page.close()


LEAFLET_PAGE = """<!doctype html><html><head><meta charset="utf-8">
<link rel="stylesheet" href="/__web/node_modules/leaflet/dist/leaflet.css">
<style>html, body, #map {margin: 0; width: 100%; height: 100%}</style></head>
<body><div id="map"></div><script type="module">
import * as L from '/__web/node_modules/leaflet/dist/leaflet-src.esm.js';
import {pmcdtLayer} from '/__web/adapters/leaflet.js';
import {featureRgb} from '/__web/src/geometry.js';
const map = L.map('map', {preferCanvas: true, zoomAnimation: false, fadeAnimation: false});
map.fitBounds([[BOUNDS[1], BOUNDS[0]], [BOUNDS[3], BOUNDS[2]]]);
let clicked = null;
const layer = pmcdtLayer(L, '/collections/COLLECTION/map', {
    onEachFeature: (f, l) => l.on('click', () => {
        clicked = {id: f.id, properties: f.properties};
    })});
layer.addTo(map);
window.test = {ready: true, map, layer, streams: () => layer.stats.streams,
    colour: (id) => featureRgb(id),
    project: (lon, lat) => { const p = map.latLngToContainerPoint([lat, lon]); return [p.x, p.y]; },
    clicked: () => clicked, clear: () => { clicked = null; },
    pixel: (x, y) => { const c = document.querySelector('.leaflet-overlay-pane canvas'),
        r = c.width / c.getBoundingClientRect().width, b = c.getBoundingClientRect(),
        m = document.getElementById('map').getBoundingClientRect();
        const d = c.getContext('2d').getImageData(Math.round((x + m.left - b.left) * r),
            Math.round((y + m.top - b.top) * r), 1, 1).data;
        return Array.from(d.slice(0, 3)); }};
</script></body></html>"""


def test_leaflet(gl_context, live):
    base, app = live
    html = LEAFLET_PAGE.replace("BOUNDS", json.dumps(NL_BOUNDS)).replace("COLLECTION", COLLECTION)
    page, requests, errors = open_page(gl_context, base, html, "")
    try:
        page.wait_for_function("test.streams() >= 1", timeout=60_000)
        page.wait_for_timeout(300)
        assert requests and "bbox=" in requests[0]
        checked = 0
        for fid, code, x, y, r in municipalities(app):
            px, py = page.evaluate(f"test.project({x}, {y})")
            if abs(page.evaluate(f"test.project({x}, {y + r})")[1] - py) < 6:
                continue
            got, want = page.evaluate(f"test.pixel({px}, {py})"), page.evaluate(
                f"test.colour({json.dumps(fid)})")
            assert np.abs(np.subtract(got, want)).max() <= 3, (code, got, want)
            page.evaluate("test.clear()")
            page.mouse.click(px, py)  # picking: the click lands on the feature's layer
            page.wait_for_function("test.clicked() !== null", timeout=10_000)
            assert page.evaluate("test.clicked().id") == fid, code
            checked += 1
        assert checked >= 5
        n, k = page.evaluate("test.streams()"), len(requests)
        page.evaluate("void test.map.panBy([250, -150], {animate: false})")
        page.wait_for_function(f"test.streams() > {n}", timeout=60_000)
        assert len(requests) > k and "bbox=" in requests[-1]
        assert errors == []
    finally:
        page.close()


DECKGL_PAGE = """<!doctype html><html><head><meta charset="utf-8">
<script src="/__web/node_modules/@deck.gl/core/dist.min.js"></script>
<script src="/__web/node_modules/@deck.gl/layers/dist.min.js"></script>
<style>html, body {margin: 0; width: 100%; height: 100%}</style></head>
<body><script type="module">
import {PmcdtDeck} from '/__web/adapters/deckgl.js';
import {featureRgb} from '/__web/src/geometry.js';
const {Deck, MapView, WebMercatorViewport, SolidPolygonLayer} = globalThis.deck;
const size = {width: innerWidth, height: innerHeight};
const fit = new WebMercatorViewport(size).fitBounds([BOUNDS.slice(0, 2), BOUNDS.slice(2)]);
let viewState = {longitude: fit.longitude, latitude: fit.latitude, zoom: fit.zoom};
const pm = new PmcdtDeck(SolidPolygonLayer, {url: '/collections/COLLECTION/map', settleMs: 50});
const deck = new Deck({views: new MapView({repeat: false}), viewState, controller: false,
    layers: [],
    deviceProps: {type: 'webgl', webgl: {preserveDrawingBuffer: true, antialias: false}},
    onViewStateChange: (e) => {
        viewState = e.viewState; deck.setProps({viewState}); pm.viewChanged(); },
    onResize: () => pm.viewChanged(), onAfterRender: () => { drawn = pm.stats.streams; },
    onLoad: () => { pm.attach(deck); window.test.ready = true; }});
let drawn = 0;
window.test = {ready: false, deck, pm, streams: () => pm.stats.streams,
    // no request pending, and the last stream drawn
    settled: () => !pm.busy && drawn === pm.stats.streams && drawn > 0,
    colour: (id) => featureRgb(id),
    project: (lon, lat) => deck.getViewports()[0].project([lon, lat]),
    pick: (x, y) => pm.pick(x, y),
    pan: (dx, dy) => { const v = deck.getViewports()[0], [lon, lat] = v.unproject([
            size.width / 2 + dx, size.height / 2 + dy]);
        viewState = {...viewState, longitude: lon, latitude: lat};
        deck.setProps({viewState}); pm.viewChanged(); },
    pixel: (x, y) => { const c = deck.getCanvas(), r = devicePixelRatio;
        const s = document.createElement('canvas');
        s.width = s.height = 1; const g = s.getContext('2d');
        g.drawImage(c, Math.round(x * r), Math.round(y * r), 1, 1, 0, 0, 1, 1);
        return Array.from(g.getImageData(0, 0, 1, 1).data.slice(0, 3)); }};
</script></body></html>"""


def test_deckgl(gl_context, live):
    """deck.gl: the stream's own triangles in a SolidPolygonLayer (no tessellation), picking."""
    base, app = live
    html = DECKGL_PAGE.replace("BOUNDS", json.dumps(NL_BOUNDS)).replace("COLLECTION", COLLECTION)
    page, requests, errors = open_page(gl_context, base, html, "")
    try:
        page.wait_for_function("test.streams() >= 1", timeout=60_000)
        page.wait_for_timeout(400)  # past the settle time of a resize
        page.wait_for_function("test.settled()", timeout=60_000)
        assert requests and "bbox=" in requests[0]

        def colour(fid):
            return page.evaluate(f"test.colour({json.dumps(fid)})")

        assert check_drawn_and_picked(page, app, colour, project="test.project") >= 5
        # deck.gl drew the stream's triangles themselves: as many indices as triangles drawn.
        got = page.evaluate("[test.pm.data.attributes.indices.length,"
                            " Array.from(test.pm.map.triangleFace).filter((f) => f >= 0).length]")
        assert got[0] == 3 * got[1] and got[1] > 100, got
        n, r = page.evaluate("test.streams()"), len(requests)
        page.evaluate("test.pan(250, -150)")
        page.wait_for_function(f"test.streams() > {n}", timeout=60_000)
        assert len(requests) > r and requests[-1] != requests[r - 1] and "bbox=" in requests[-1]
        page.wait_for_function("test.settled()", timeout=60_000)
        assert check_drawn_and_picked(page, app, colour, project="test.project") >= 3
        assert errors == []
    finally:
        page.close()
