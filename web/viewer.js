// The pmcdt map viewer: lists the server's collections, asks for the map of
// the current view as a pmcdt stream (/collections/{id}/map?bbox=...),
// decodes it in the page with pmcdt.js and draws it on a canvas: faces filled
// (one colour per feature), map edges bold, the other Delaunay edges thin,
// Steiner points marked.  Hovering locates the triangle under the cursor and
// shows its feature's attributes; dragging pans, the wheel zooms, and each
// settled view is a new bbox request.
//
// A tiled collection (one whose document links its tiles, rel "tiles") is drawn from the tiles
// that cover the view, each fetched once (/collections/{id}/tiles/{z}/{x}/{y}), decoded in the
// worker and kept: the tiles share the map's grid and colours, and the lines they were cut
// along are not drawn, so the map shows no seam.
//
// Lon/lat collections are shown in Web Mercator (the map looks like a map), optionally over
// XYZ basemap tiles whose URL the user gives (?basemap=...{z}/{x}/{y}..., none by default:
// the viewer needs no internet).
//
// Coordinates: the stream's nodes are integers on the collection's grid
// (every clipped map of a collection shares the whole map's grid); the
// header's grid maps them to the collection's CRS, where the view lives.
// For drawing, each stream's nodes are shifted to "local" coordinates (minus
// the stream's lowest node, scaled down only for huge grids) so that canvas
// paths, which browsers keep in single precision, stay exact at any zoom.

import {decode, decodeInWorker, StreamError, MEDIA_TYPE} from './pmcdt.js';
import {TriangleIndex} from './src/locate.js';
import {LevelStream} from './src/refine.js';

const CRS84_URIS = new Set(['http://www.opengis.net/def/crs/OGC/1.3/CRS84',
    'http://www.opengis.net/def/crs/EPSG/0/4326']);
const DEBOUNCE_MS = 250;  // a new bbox request this long after the view settles
const MAX_VIEW_TILES = 256;  // a view needing more tiles than this is drawn from /map instead
const KEEP_TILES = 512;  // decoded tiles kept (those of the view always)
const GRID_TOP = 2 ** 30 - 1;
const MIN_PPU_FACTOR = 0.05;  // zoom-out limit, relative to the whole-map fit

const $ = (id) => document.getElementById(id);
const canvas = $('map');
const ctx = canvas.getContext('2d');
const stage = $('stage');

const state = {
    collections: [],
    collection: null,      // the collection document being shown
    mode: 'lonlat',        // 'lonlat' | 'planar' (bbox in source units) | 'projected'
    toCrs84: null,         // projected collections: linear CRS -> CRS84 estimate
    view: null,            // {cx, cy, ppu, kx}: plane point at the centre, pixels per plane unit
    basemap: fromHash().basemap,  // XYZ URL template, '' for none
    tiles: new Map(),      // basemap tile URL -> Image
    fitPpu: 0,
    map: null,             // the last stream, prepared for drawing (see prepare())
    overview: null,        // the whole map, drawn beneath clipped streams for context
    tilesHref: null,       // a tiled collection's tiles URL (its tiles replace the /map streams)
    levels: null,          // `#id&levels`: the whole map's levels, refined on zoom (src/refine.js)
    tileset: null,         // its last /tiles answer: tiling, grid, the tiles of the view
    tileMaps: new Map(),   // "z/x/y" -> the tile's stream, prepared
    viewTiles: [],         // the keys of the tiles covering the view
    seq: 0,                // request sequence: only the latest answer is drawn
    controller: null,
    timer: 0,
    streams: 0,            // streams decoded and drawn
    frames: 0,
    requests: [],          // every map request: {url, bbox, status}
    last: null,            // the last stream: {url, bbox, bytes, decodeMs, fetchMs, ...}
    errors: [],            // messages shown to the user
    hover: null,
};

// ----------------------------------------------------------------- helpers

/** The page's fragment: `#collection` or `#collection&basemap=URL` (the server's own URL
 * takes no viewer parameters). */
function fromHash() {
    const h = location.hash.slice(1), i = h.indexOf('&');
    const q = new URLSearchParams(i < 0 ? '' : h.slice(i + 1));
    return {id: decodeURIComponent(i < 0 ? h : h.slice(0, i)), basemap: q.get('basemap') ?? '',
        levels: q.has('levels')};
}

function setHash(id, basemap) {
    const q = basemap ? `&${new URLSearchParams({basemap})}` : '';
    history.replaceState(null, '', `#${encodeURIComponent(id ?? '')}${q}`);
}

const fmtInt = (v) => v.toLocaleString('en-US');

function featureColour(id) {
    // FNV-1a of the feature id: a feature keeps its colour in every stream
    // (feature indices are per stream, ids are not).
    let h = 0x811c9dc5;
    const s = String(id);
    for (let i = 0; i < s.length; i++) {
        h ^= s.charCodeAt(i);
        h = Math.imul(h, 0x01000193) >>> 0;
    }
    const hue = h % 360, sat = 42 + ((h >>> 9) % 24), light = 68 + ((h >>> 17) % 14);
    return `hsl(${hue} ${sat}% ${light}%)`;
}

function el(tag, text, cls) {
    const e = document.createElement(tag);
    if (text !== undefined) e.textContent = text;
    if (cls) e.className = cls;
    return e;
}

function propertiesTable(feature) {
    const table = el('table');
    const rows = [['id', feature.id], ...Object.entries(feature.properties ?? {})];
    for (const [k, v] of rows) {
        const tr = el('tr');
        tr.append(el('th', k), el('td', v === null ? 'null' : typeof v === 'object' ? JSON.stringify(v) : String(v)));
        table.append(tr);
    }
    return table;
}

function showMessage(text, kind = 'info') {
    const m = $('message');
    m.textContent = text;
    m.className = kind;
    m.hidden = false;
    if (kind === 'error') {
        state.errors.push(text);
        console.error(`pmcdt viewer: ${text}`);
    }
}

function clearMessage() {
    $('message').hidden = true;
}

class HttpError extends Error {
    constructor(status, description) {
        super(`HTTP ${status}: ${description}`);
        this.name = 'HttpError';
        this.status = status;
    }
}

async function errorDescription(response) {
    // The server answers errors with {"code", "description"}; anything else is shown raw.
    const text = await response.text();
    try {
        const body = JSON.parse(text);
        if (body && typeof body.description === 'string') return `${body.code ?? 'error'}: ${body.description}`;
    } catch { /* not JSON */ }
    return text.slice(0, 300) || response.statusText;
}

function describeError(e) {
    if (e instanceof StreamError) {
        return `The decoder rejected the stream (section ${e.section}):\n${e.message}`;
    }
    if (e instanceof HttpError) return `The server refused the request: ${e.message}`;
    return `Request failed: ${e.message ?? e}`;
}

// ----------------------------------------------------------------- the view

function size() {
    return [stage.clientWidth || 1, stage.clientHeight || 1];
}

// The plane the view lives in: Web Mercator for lon/lat (y = the Mercator ordinate in degrees
// at the equator's scale, 180 at latitude 85.05), the CRS itself otherwise.
const DEG = Math.PI / 180, MAX_LAT = 85.0511287798;
const mercY = (lat) => Math.log(Math.tan(Math.PI / 4 + Math.max(-MAX_LAT, Math.min(MAX_LAT, lat)) * DEG / 2)) / DEG;
const mercLat = (y) => (2 * Math.atan(Math.exp(y * DEG)) - Math.PI / 2) / DEG;

function toPlane(x, y) {
    return state.mode === 'lonlat' ? [x, mercY(y)] : [x, y];
}

function fromPlane(x, y) {
    return state.mode === 'lonlat' ? [x, mercLat(y)] : [x, y];
}

function planeToScreen(x, y) {
    const v = state.view, [w, h] = size();
    return [w / 2 + (x - v.cx) * v.ppu * v.kx, h / 2 - (y - v.cy) * v.ppu];
}

function screenToPlane(sx, sy) {
    const v = state.view, [w, h] = size();
    return [v.cx + (sx - w / 2) / (v.ppu * v.kx), v.cy - (sy - h / 2) / v.ppu];
}

function crsToScreen(x, y) {
    return planeToScreen(...toPlane(x, y));
}

function screenToCrs(sx, sy) {
    return fromPlane(...screenToPlane(sx, sy));
}

function viewBbox() {
    const [w, h] = size();
    const [x0, y1] = screenToCrs(0, 0), [x1, y0] = screenToCrs(w, h);
    return [x0, y0, x1, y1];
}

function fit(bounds) {
    const [x0, y0] = toPlane(bounds[0], bounds[1]), [x1, y1] = toPlane(bounds[2], bounds[3]), [w, h] = size();
    const kx = 1; // Mercator is conformal: no aspect correction
    const dx = Math.max(x1 - x0, 1e-12), dy = Math.max(y1 - y0, 1e-12);
    const ppu = 0.94 * Math.min(w / (dx * kx), h / dy);
    state.view = {cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, ppu, kx};
    state.fitPpu = ppu;
}

function extentOf(collection) {
    const b = collection?.extent?.spatial?.bbox?.[0];
    return Array.isArray(b) && b.length >= 4 ? [b[0], b[1], b[2], b[3]] : null;
}

/** The bbox parameter of the current view (CRS84, or source units), or null: outside the data. */
function requestBbox() {
    const ext = extentOf(state.collection);
    let [x0, y0, x1, y1] = viewBbox();
    if (state.mode === 'projected') {
        if (!state.toCrs84) return undefined;  // no whole map yet: ask for it without bbox
        // A linear estimate of CRS -> CRS84 (from the whole map's two corners:
        // the page has no projection library), padded by a part of the view and
        // of the whole map so that the box the server reprojects still covers
        // the view where the projection bends away from the estimate (grid
        // convergence: far from a UTM zone's meridian, lines of constant y
        // cross latitudes).  The cost is a larger area encoded at deep zoom.
        const t = state.toCrs84, w = state.overview.crsBounds;
        const margin = 0.06 * Math.max(w[2] - w[0], w[3] - w[1]);
        const dx = (x1 - x0) * 0.08 + margin, dy = (y1 - y0) * 0.08 + margin;
        [x0, y0, x1, y1] = [t.x(x0 - dx), t.y(y0 - dy), t.x(x1 + dx), t.y(y1 + dy)];
    }
    if (ext) {
        x0 = Math.max(x0, ext[0]); y0 = Math.max(y0, ext[1]);
        x1 = Math.min(x1, ext[2]); y1 = Math.min(y1, ext[3]);
        if (!(x0 < x1 && y0 < y1)) return null;
    }
    if (state.mode !== 'planar') {
        y0 = Math.max(y0, -90); y1 = Math.min(y1, 90);
    }
    return [x0, y0, x1, y1];
}

// ----------------------------------------------------------------- streams

/** Everything drawing and hovering need from a decoded stream, computed once.  `box`: a
 * tile's grid box [x0, y0, x1, y1], whose border edges (the cut, not the map's) are left out. */
function prepare(d, box = null) {
    const P = d.points, n = P.length / 2, T = d.triangles, M = T.length / 3;
    let gx = Infinity, gy = Infinity, hx = -Infinity, hy = -Infinity;
    for (let k = 0; k < n; k++) {
        const x = P[2 * k], y = P[2 * k + 1];
        if (x < gx) gx = x; if (x > hx) hx = x;
        if (y < gy) gy = y; if (y > hy) hy = y;
    }
    const range = Math.max(hx - gx, hy - gy, 1);
    const k = range > 2 ** 22 ? 2 ** 22 / range : 1;
    // Local coordinates: the plane relative to the lowest node, in about grid units.
    const g = d.header.grid, [px0, py0] = toPlane(g.origin[0] + gx * g.scale[0], g.origin[1] + gy * g.scale[1]);
    const sx = g.scale[0] / k, sy = g.scale[1] / k; // plane units per local unit (about)
    const L = new Float64Array(2 * n);
    for (let i = 0; i < n; i++) {
        const [px, py] = toPlane(g.origin[0] + P[2 * i] * g.scale[0], g.origin[1] + P[2 * i + 1] * g.scale[1]);
        L[2 * i] = (px - px0) / sx;
        L[2 * i + 1] = (py - py0) / sy;
    }
    const fills = new Map();  // feature index -> Path2D of its triangles
    for (let t = 0; t < M; t++) {
        const f = d.triangleFace[t];
        if (f < 0) continue;
        let p = fills.get(f);
        if (!p) fills.set(f, p = new Path2D());
        const a = 2 * T[3 * t], b = 2 * T[3 * t + 1], c = 2 * T[3 * t + 2];
        p.moveTo(L[a], L[a + 1]); p.lineTo(L[b], L[b + 1]); p.lineTo(L[c], L[c + 1]); p.closePath();
    }
    const thin = new Path2D(), bold = new Path2D();
    const E = d.edges.length / 2;
    let lengthSum = 0;
    for (let e = 0; e < E; e++) {
        const a = 2 * d.edges[2 * e], b = 2 * d.edges[2 * e + 1];
        if (box && alongBorder(P, a, b, box)) continue;
        const p = d.edgeIsMap[e] ? bold : thin;
        p.moveTo(L[a], L[a + 1]); p.lineTo(L[b], L[b + 1]);
        lengthSum += Math.hypot(L[b] - L[a], L[b + 1] - L[a + 1]);
    }
    const steiner = [];
    for (let i = 0; i < n; i++) if (d.steiner[i]) steiner.push(i);
    return {
        d, L, k, gx, gy, fills, thin, bold, steiner, meanEdge: E ? lengthSum / E : 0,
        colours: d.features.map((f) => featureColour(f.id)),
        // local -> plane: X = ox + Lx * sx, Y = oy + Ly * sy
        ox: px0, oy: py0, sx, sy,
        index: new TriangleIndex(P, T),
        crsBounds: [g.origin[0] + gx * g.scale[0], g.origin[1] + gy * g.scale[1],
            g.origin[0] + hx * g.scale[0], g.origin[1] + hy * g.scale[1]],
    };
}

/** Whether the segment of nodes a, b (offsets into P) runs along a side of a tile's box. */
function alongBorder(P, a, b, box) {
    const xa = P[a], ya = P[a + 1], xb = P[b], yb = P[b + 1];
    return (xa === xb && (xa === box[0] || xa === box[2])) || (ya === yb && (ya === box[1] || ya === box[3]));
}

/** The closed grid box of tile (x, y) of a tiling ({origin, size}), as the server cuts it. */
function tileBox(tiling, x, y) {
    const [ox, oy] = tiling.origin, s = tiling.size;
    return [Math.min(ox + x * s, GRID_TOP), Math.min(oy + y * s, GRID_TOP),
        Math.min(ox + (x + 1) * s, GRID_TOP), Math.min(oy + (y + 1) * s, GRID_TOP)];
}

/** The prepared streams drawn now: the view's tiles (those decoded) or the last stream. */
function shownMaps() {
    if (!state.tilesHref) return state.map ? [state.map] : [];
    const out = [];
    for (const k of state.viewTiles) {
        const m = state.tileMaps.get(k);
        if (m) out.push(m);
    }
    return out.length || !state.map ? out : [state.map];
}

// ----------------------------------------------------------------- drawing

function layerTransform(m) {
    // local -> CSS pixels: sx = a * Lx + e, sy = dd * Ly + f
    const v = state.view, [w, h] = size();
    const a = m.sx * v.ppu * v.kx, dd = -m.sy * v.ppu;
    const e = w / 2 + (m.ox - v.cx) * v.ppu * v.kx, f = h / 2 - (m.oy - v.cy) * v.ppu;
    return {a, dd, e, f};
}

function drawLayer(m, dpr, {faceAlpha = 1, edges = true}) {
    const {a, dd, e, f} = layerTransform(m);
    ctx.setTransform(a * dpr, 0, 0, dd * dpr, e * dpr, f * dpr);
    ctx.globalAlpha = faceAlpha;
    for (const [face, path] of m.fills) {
        ctx.fillStyle = m.colours[face];
        ctx.fill(path);
    }
    ctx.globalAlpha = 1;
    if (!edges) return;
    const px = 1 / Math.sqrt(Math.abs(a * dd));  // one CSS pixel in local units
    ctx.lineJoin = 'round';
    ctx.lineCap = 'round';
    if ($('show-edges').checked) {
        // Fade the thin edges when they crowd together (mean edge under ~12 px).
        const meanPx = m.meanEdge / px;
        ctx.strokeStyle = `rgba(70, 70, 70, ${Math.min(0.7, Math.max(0.12, meanPx / 18))})`;
        ctx.lineWidth = 0.7 * px;
        ctx.stroke(m.thin);
    }
    ctx.strokeStyle = '#1b1b1b';
    ctx.lineWidth = 1.6 * px;
    ctx.stroke(m.bold);
    if ($('show-steiner').checked && m.steiner.length) {
        ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
        const [w, h] = size(), r = 2.2;
        const dots = new Path2D();
        for (const i of m.steiner) {
            const x = a * m.L[2 * i] + e, y = dd * m.L[2 * i + 1] + f;
            if (x < -r || y < -r || x > w + r || y > h + r) continue;
            dots.moveTo(x + r, y);
            dots.arc(x, y, r, 0, 2 * Math.PI);
        }
        ctx.fillStyle = '#d81b60';
        ctx.fill(dots);
    }
}

/** XYZ basemap tiles under the map (lon/lat collections, when the user gave a URL). */
function drawBasemap(dpr) {
    const tpl = state.basemap, v = state.view;
    if (!tpl || state.mode !== 'lonlat') return;
    const [w, h] = size();
    const z = Math.max(0, Math.min(20, Math.round(Math.log2((v.ppu * 360) / 256))));
    const n = 2 ** z, span = 360 / n; // a tile's side in plane units
    const [x0, y1] = screenToPlane(0, 0), [x1, y0] = screenToPlane(w, h);
    const i0 = Math.max(0, Math.floor((x0 + 180) / span)), i1 = Math.min(n - 1, Math.floor((x1 + 180) / span));
    const j0 = Math.max(0, Math.floor((180 - y1) / span)), j1 = Math.min(n - 1, Math.floor((180 - y0) / span));
    if ((i1 - i0 + 1) * (j1 - j0 + 1) > 400) return;
    if (state.tiles.size > 600) state.tiles.clear();
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const side = span * v.ppu * v.kx;
    for (let j = j0; j <= j1; j++) {
        for (let i = i0; i <= i1; i++) {
            const url = tpl.replaceAll('{z}', z).replaceAll('{x}', i).replaceAll('{y}', j);
            let img = state.tiles.get(url);
            if (!img) {
                img = new Image();
                img.crossOrigin = 'anonymous';
                img.onload = redraw;
                img.src = url;
                state.tiles.set(url, img);
            }
            if (!img.complete || !img.naturalWidth) continue;
            const [sx, sy] = planeToScreen(-180 + i * span, 180 - j * span);
            ctx.drawImage(img, sx, sy, side, side);
        }
    }
}

function draw() {
    const dpr = window.devicePixelRatio || 1, [w, h] = size();
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
        canvas.width = Math.round(w * dpr);
        canvas.height = Math.round(h * dpr);
    }
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    if (!state.view) return;
    drawBasemap(dpr);
    if (state.overview && state.overview !== state.map) {
        drawLayer(state.overview, dpr, {faceAlpha: 0.35, edges: false});
    }
    for (const m of shownMaps()) drawLayer(m, dpr, {});
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    state.frames++;
}

let frameQueued = false;
function redraw() {
    if (frameQueued) return;
    frameQueued = true;
    requestAnimationFrame(() => {
        frameQueued = false;
        draw();
    });
}

// ----------------------------------------------------------------- requests

function scheduleRequest() {
    clearTimeout(state.timer);
    state.timer = setTimeout(requestMap, DEBOUNCE_MS);
}

function fmtCoord(v) {
    return Number(v.toPrecision(10)).toString();
}

async function requestMap() {
    clearTimeout(state.timer);
    state.timer = 0;
    const c = state.collection;
    if (!c || !state.view) return;
    const seq = ++state.seq;
    state.controller?.abort();
    const controller = state.controller = new AbortController();
    const bbox = requestBbox();
    if (bbox === null) {
        showMessage('This view lies outside the collection\'s extent: nothing to request.');
        return;
    }
    if (state.tilesHref && state.mode !== 'projected') {
        requestTiles(seq, controller, bbox);
        return;
    }
    if (state.levels) {
        requestLevel(seq, controller);
        return;
    }
    const url = new URL(`collections/${encodeURIComponent(c.id)}/map`, document.baseURI);
    const record = startRequest(url, bbox);
    try {
        const t0 = performance.now();
        const response = await fetch(url, {headers: {Accept: MEDIA_TYPE}, signal: controller.signal});
        record.status = response.status;
        if (response.status === 204) {
            if (seq !== state.seq) return;
            state.map = null;
            state.last = {...record, bytes: 0, decodeMs: 0, fetchMs: performance.now() - t0};
            showMessage('No feature lies in this view.');
            updateStats();
            redraw();
            return;
        }
        if (!response.ok) throw new HttpError(response.status, await errorDescription(response));
        const buffer = await response.arrayBuffer();
        const fetchMs = performance.now() - t0;
        if (seq !== state.seq) return;
        const t1 = performance.now(), bytes = buffer.byteLength;
        // Off the main thread: a large stream never blocks panning (decode where no Worker is).
        const d = await (typeof Worker === 'function' ? decodeInWorker(buffer) : decode(buffer));
        const decodeMs = performance.now() - t1;
        if (seq !== state.seq) return;
        const m = prepare(d);
        m.prepareMs = performance.now() - t1 - decodeMs;
        state.map = m;
        if (state.mode === 'lonlat' && !overlaps(m.crsBounds, extentOf(c))) {
            // The stream is not in lon/lat after all (a server that names the
            // source CRS elsewhere): its coordinates are projected.
            state.mode = 'projected';
            state.view.ready = false;
        }
        if (!bbox || isWholeMap(bbox)) {
            state.overview = m;
            if (state.mode === 'projected' && !state.toCrs84) setProjectedEstimate(m);
        }
        if (!state.view.ready) {
            // A projected collection's first (whole) map sets the view; fit()
            // makes a new view object, so mark it ready afterwards.
            if (state.mode === 'projected') fit(m.crsBounds);
            state.view.ready = true;
        }
        shown({...record, bytes, fetchMs, decodeMs, prepareMs: m.prepareMs,
            etag: response.headers.get('ETag')});
    } catch (e) {
        failed(e, record, seq);
    } finally {
        if (seq === state.seq) $('busy').hidden = true;
    }
}

/** The view's pixel in grid cells (the finer direction). */
function cellsPerPixel(grid) {
    const [w, h] = size(), [x0, y0] = screenToCrs(w / 2, h / 2), [x1, y1] = screenToCrs(w / 2 + 1, h / 2 + 1);
    return Math.min(Math.abs(x1 - x0) / Math.abs(grid.scale[0]), Math.abs(y1 - y0) / Math.abs(grid.scale[1]));
}

/** `#id&levels`: the next step of the whole map's levels (level 0, then the refinements the
 * view needs), drawn when in; then the next one, until the view's level is held. */
async function requestLevel(seq, controller) {
    const lv = state.levels, url = lv.next(lv.grid ? cellsPerPixel(lv.grid) : 0);
    if (url === null) return;
    const record = startRequest(url, null);
    try {
        const t0 = performance.now();
        const response = await fetch(url, {headers: {Accept: MEDIA_TYPE}, signal: controller.signal});
        record.status = response.status;
        if (!response.ok) throw new HttpError(response.status, await errorDescription(response));
        const buffer = await response.arrayBuffer(), fetchMs = performance.now() - t0, t1 = performance.now();
        const m = prepare(lv.take(buffer));  // applied even if a newer view came: it is kept
        const decodeMs = performance.now() - t1;
        state.map = state.overview = m;
        if (state.mode === 'projected' && !state.toCrs84) setProjectedEstimate(m);
        if (!state.view.ready) {
            if (state.mode === 'projected') fit(m.crsBounds);
            state.view.ready = true;
        }
        shown({...record, bytes: buffer.byteLength, fetchMs, decodeMs, level: m.d.level});
        Object.assign(record, {bytes: buffer.byteLength, fetchMs, decodeMs});
        record.pictureMs = state.last.pictureMs = performance.now() - t0;  // request to picture
        if (seq === state.seq) requestMap();
    } catch (e) {
        failed(e, record, seq);
    } finally {
        if (seq === state.seq) $('busy').hidden = true;
    }
}

/** A request of the view's bbox (null: the whole map) to `url`, recorded; the busy sign on. */
function startRequest(url, bbox) {
    if (bbox) url.searchParams.set('bbox', bbox.map(fmtCoord).join(','));
    const record = {url: url.pathname + url.search, bbox: bbox ?? null, view: viewBbox(), status: 'pending'};
    state.requests.push(record);
    $('busy').hidden = false;
    return record;
}

/** The answer of a request is drawn: the panel and the counters follow. */
function shown(last) {
    state.last = last;
    state.streams++;
    clearMessage();
    draw();
    updateStats();
    document.body.dataset.streams = String(state.streams);
}

/** A request failed: said to the user, unless it was aborted (a newer view took over). */
function failed(e, record, seq) {
    if (e.name === 'AbortError') {
        for (const r of state.requests) if (r.status === 'pending') r.status = 'aborted';
        return;
    }
    record.status = record.status === 'pending' ? 'failed' : record.status;
    if (seq === state.seq) showMessage(describeError(e), 'error');
    updateStats();
}

/** A tiled collection's view: the tiles its bbox touches (from /tiles), those not decoded yet
 * fetched and decoded in the worker, each drawn as it arrives. */
async function requestTiles(seq, controller, bbox) {
    const url = new URL(state.tilesHref, document.baseURI), record = startRequest(url, bbox);
    try {
        const t0 = performance.now();
        const response = await fetch(url, {headers: {Accept: 'application/json'}, signal: controller.signal});
        record.status = response.status;
        if (!response.ok) throw new HttpError(response.status, await errorDescription(response));
        const ts = await response.json();
        if (seq !== state.seq) return;
        if (ts.tiles.length > MAX_VIEW_TILES) { // zoomed far out: the server's stitched map instead
            showMessage(`This view needs ${ts.tiles.length} tiles; zoom in to see them.`);
            record.status = 'too many tiles';
            return;
        }
        state.tileset = ts;
        state.viewTiles = ts.tiles.map((t) => `${t.z}/${t.x}/${t.y}`);
        let bytes = 0, decodeMs = 0, fetched = 0;
        await Promise.all(ts.tiles.map(async (t) => {
            const key = `${t.z}/${t.x}/${t.y}`;
            if (state.tileMaps.has(key)) return;
            const href = new URL(t.href, document.baseURI);
            const rec = {url: href.pathname, bbox: null, tile: key, status: 'pending'};
            state.requests.push(rec);
            const r = await fetch(href, {headers: {Accept: MEDIA_TYPE}, signal: controller.signal});
            rec.status = r.status;
            if (!r.ok) throw new HttpError(r.status, await errorDescription(r));
            const buffer = await r.arrayBuffer(), t1 = performance.now();
            bytes += buffer.byteLength;
            const d = await (typeof Worker === 'function' ? decodeInWorker(buffer) : decode(buffer));
            decodeMs += performance.now() - t1;
            fetched++;
            state.tileMaps.set(key, prepare(d, tileBox(ts.tiling, t.x, t.y)));
            if (seq === state.seq) redraw();
        }));
        if (seq !== state.seq) return;
        forgetTiles();
        shown({...record, bytes, fetchMs: performance.now() - t0, decodeMs, tiles: ts.tiles.length,
            fetched});
    } catch (e) {
        failed(e, record, seq);
    } finally {
        if (seq === state.seq) $('busy').hidden = true;
    }
}

/** Drops the decoded tiles beyond KEEP_TILES, oldest first, never those of the view. */
function forgetTiles() {
    const keep = new Set(state.viewTiles);
    for (const k of state.tileMaps.keys()) {
        if (state.tileMaps.size <= KEEP_TILES) break;
        if (!keep.has(k)) state.tileMaps.delete(k);
    }
}

function overlaps(a, b) {
    return !b || (a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]);
}

function isWholeMap(bbox) {
    const ext = extentOf(state.collection);
    return ext && bbox[0] <= ext[0] && bbox[1] <= ext[1] && bbox[2] >= ext[2] && bbox[3] >= ext[3];
}

function setProjectedEstimate(m) {
    const ext = extentOf(state.collection), b = m.crsBounds;
    if (!ext) return;
    const lin = (u0, u1, v0, v1) => (u) => v0 + (u - u0) * (v1 - v0) / ((u1 - u0) || 1);
    state.toCrs84 = {x: lin(b[0], b[2], ext[0], ext[2]), y: lin(b[1], b[3], ext[1], ext[3])};
}

// ----------------------------------------------------------------- panel

function updateStats() {
    const dl = $('stats');
    dl.replaceChildren();
    const row = (k, v) => dl.append(el('dt', k), el('dd', v));
    const c = state.collection;
    if (c) row('collection', c.id);
    const last = state.last;
    if (!last) {
        row('status', state.requests.length ? 'waiting for the first stream' : 'no request yet');
        return;
    }
    const req = el('dd', last.bbox ? `bbox ${last.bbox.map((v) => Number(v.toPrecision(7))).join(', ')}`
        : 'whole map');
    req.title = decodeURIComponent(last.url);
    dl.append(el('dt', 'request'), req);
    row('bytes', `${fmtInt(last.bytes)} B`);
    row('decode', `${last.decodeMs.toFixed(1)} ms`);
    row('fetch', `${last.fetchMs.toFixed(1)} ms`);
    if (last.tiles !== undefined) row('tiles', `${fmtInt(last.tiles)} (${fmtInt(last.fetched)} fetched)`);
    const maps = shownMaps();
    if (maps.length) {
        const h = {nodes: 0, original: 0, triangles: 0, map_edges: 0, edges: 0, features: 0};
        for (const m of maps) for (const k of Object.keys(h)) h[k] += m.d.header.counts[k];
        row('nodes', `${fmtInt(h.nodes)} (${fmtInt(h.nodes - h.original)} Steiner)`);
        row('triangles', fmtInt(h.triangles));
        row('map edges', `${fmtInt(h.map_edges)} of ${fmtInt(h.edges)}`);
        row(maps.length > 1 ? 'features (by tile)' : 'features', fmtInt(h.features));
        row('profile', maps[0].d.profile);
        row('crs', String(maps[0].d.grid.crs));
    }
    if (state.errors.length) row('errors', String(state.errors.length));
}

/** The triangle and face (feature index, -1: none) of the stream at CRS point (X, Y). */
function hitTest(m, X, Y) {
    const g = m.d.header.grid;
    const t = m.index.locate((X - g.origin[0]) / g.scale[0], (Y - g.origin[1]) / g.scale[1]);
    return {triangle: t, face: t >= 0 ? m.d.triangleFace[t] : -1};
}

/** The shown stream holding CRS point (X, Y) (a tile's, or the last stream), with its hit. */
function mapAt(X, Y) {
    const maps = shownMaps();
    for (const m of maps) {
        const hit = hitTest(m, X, Y);
        if (hit.face >= 0) return {m, hit};
    }
    return maps.length ? {m: maps[0], hit: hitTest(maps[0], X, Y)} : null;
}

function showFeature(clientX, clientY) {
    const tip = $('tooltip'), panel = $('feature');
    if (!shownMaps().length || !state.view) {
        tip.hidden = true;
        return;
    }
    const rect = canvas.getBoundingClientRect();
    const sx = clientX - rect.left, sy = clientY - rect.top;
    const [X, Y] = screenToCrs(sx, sy);
    const {m, hit} = mapAt(X, Y);
    $('cursor').textContent = `${X.toFixed(6)}, ${Y.toFixed(6)}${m.d.grid.crs ? ` (${m.d.grid.crs})` : ''}`;
    const {triangle: t, face} = hit;
    state.hover = {triangle: t, face};
    if (face < 0) {
        tip.hidden = true;
        panel.replaceChildren(el('p', t >= 0 ? `triangle ${t}: outside every feature` : 'no triangle here', 'hint'));
        return;
    }
    const feature = m.d.features[face];
    tip.replaceChildren(el('div', `feature ${feature.id}`, 'title'), propertiesTable(feature));
    tip.hidden = false;
    const tw = tip.offsetWidth, th = tip.offsetHeight, [w, h] = size();
    tip.style.left = `${Math.min(sx + 14, w - tw - 4)}px`;
    tip.style.top = `${sy + 16 + th > h ? sy - th - 10 : sy + 16}px`;
    panel.replaceChildren(propertiesTable(feature),
        el('p', `triangle ${t}, feature index ${face} of this stream`, 'hint'));
}

// ----------------------------------------------------------------- events

let drag = null;
canvas.addEventListener('pointerdown', (ev) => {
    if (!state.view || ev.button !== 0) return;
    drag = {x: ev.clientX, y: ev.clientY, cx: state.view.cx, cy: state.view.cy};
    canvas.setPointerCapture(ev.pointerId);
    canvas.classList.add('dragging');
});
canvas.addEventListener('pointermove', (ev) => {
    if (drag) {
        const v = state.view;
        v.cx = drag.cx - (ev.clientX - drag.x) / (v.ppu * v.kx);
        v.cy = drag.cy + (ev.clientY - drag.y) / v.ppu;
        $('tooltip').hidden = true;
        redraw();
        scheduleRequest();
        return;
    }
    showFeature(ev.clientX, ev.clientY);
});
const endDrag = () => {
    drag = null;
    canvas.classList.remove('dragging');
};
canvas.addEventListener('pointerup', endDrag);
canvas.addEventListener('pointercancel', endDrag);
canvas.addEventListener('pointerleave', () => { if (!drag) $('tooltip').hidden = true; });
canvas.addEventListener('wheel', (ev) => {
    if (!state.view) return;
    ev.preventDefault();
    const rect = canvas.getBoundingClientRect();
    const sx = ev.clientX - rect.left, sy = ev.clientY - rect.top;
    const [X, Y] = screenToPlane(sx, sy);
    const v = state.view;
    const unit = ev.deltaMode === 1 ? 33 : ev.deltaMode === 2 ? 400 : 1;
    const factor = Math.exp(-ev.deltaY * unit * 0.0015);
    v.ppu = Math.max(state.fitPpu * MIN_PPU_FACTOR, v.ppu * factor);
    // Keep the point under the cursor where it is.
    const [X2, Y2] = screenToPlane(sx, sy);
    v.cx += X - X2;
    v.cy += Y - Y2;
    redraw();
    scheduleRequest();
}, {passive: false});
new ResizeObserver(() => {
    draw();
    if (state.view) scheduleRequest();
}).observe(stage);
$('basemap').value = state.basemap;
$('basemap').addEventListener('change', (ev) => {
    state.basemap = ev.target.value.trim();
    state.tiles.clear();
    setHash(state.collection?.id, state.basemap);
    redraw();
});
$('show-edges').addEventListener('change', redraw);
$('show-steiner').addEventListener('change', redraw);
$('reset').addEventListener('click', () => {
    resetView();
    requestMap();
});
window.addEventListener('hashchange', () => {
    const id = fromHash().id;
    if (state.collections.length && id && id !== state.collection?.id) {
        $('collection').value = id;
        selectCollection(id);
    }
});
$('collection').addEventListener('change', (ev) => {
    selectCollection(ev.target.value);
    setHash(ev.target.value, state.basemap);
});

// ----------------------------------------------------------------- start

function resetView() {
    const c = state.collection, ext = extentOf(c);
    if (state.mode === 'projected') {
        if (state.overview) fit(state.overview.crsBounds);
        else state.view = {cx: 0, cy: 0, ppu: 1, kx: 1};
    } else if (ext) {
        fit(ext);
        state.view.ready = true;
    }
}

function selectCollection(id) {
    const c = state.collections.find((x) => x.id === id);
    if (!c) {
        showMessage(`No collection ${JSON.stringify(id)} on this server; pick one of ` +
            `${state.collections.map((x) => x.id).join(', ')}.`, 'error');
        $('collection').selectedIndex = -1;
        return;
    }
    state.collection = c;
    // The stream is in the source CRS: lon/lat, projected (the bbox parameter
    // is CRS84 all the same), or unknown planar units (the bbox is in them).
    const extentCrs = c.extent?.spatial?.crs;
    const sourceCrs = c['pmcdt:sourceCrs'] ?? c.storageCrs;
    state.mode = extentCrs && !CRS84_URIS.has(extentCrs) ? 'planar'
        : sourceCrs && !CRS84_URIS.has(sourceCrs) ? 'projected' : 'lonlat';
    state.map = state.overview = state.toCrs84 = state.last = state.tileset = null;
    state.tilesHref = c.links?.find((l) => l.rel === 'tiles')?.href ?? null;
    state.levels = fromHash().levels && !state.tilesHref
        ? new LevelStream(new URL(`collections/${encodeURIComponent(c.id)}/map`, document.baseURI)) : null;
    state.tileMaps.clear();
    state.viewTiles = [];
    resetView();
    updateStats();
    draw();
    requestMap();
}

async function start() {
    try {
        const r = await fetch(new URL('collections', document.baseURI), {headers: {Accept: 'application/json'}});
        if (!r.ok) throw new HttpError(r.status, await errorDescription(r));
        state.collections = (await r.json()).collections ?? [];
    } catch (e) {
        showMessage(`Cannot list the collections: ${describeError(e)}`, 'error');
        return;
    }
    const select = $('collection');
    select.replaceChildren(...state.collections.map((c) => {
        const o = el('option', c.title && c.title !== c.id ? `${c.id} — ${c.title}` : c.id);
        o.value = c.id;
        return o;
    }));
    if (!state.collections.length) {
        showMessage('This server has no collections.', 'error');
        return;
    }
    select.disabled = false;
    // The page's hash names the collection (#gm_features); an unknown one is
    // reported, not silently replaced.
    const wanted = fromHash().id || state.collections[0].id;
    select.value = wanted;
    selectCollection(wanted);
}

// For tests and the console: the state and the view's coordinate maps.
window.pmcdtViewer = {
    state,
    crsToClient(x, y) {
        const rect = canvas.getBoundingClientRect(), [sx, sy] = crsToScreen(x, y);
        return [rect.left + sx, rect.top + sy];
    },
    clientToCrs(x, y) {
        const rect = canvas.getBoundingClientRect();
        return screenToCrs(x - rect.left, y - rect.top);
    },
    /** What hovering client point (x, y) finds: {triangle, face, id} (id null: no feature). */
    featureAt(x, y) {
        const [X, Y] = this.clientToCrs(x, y), found = mapAt(X, Y);
        if (!found) return null;
        const {m, hit} = found;
        return {...hit, id: hit.face >= 0 ? m.d.features[hit.face].id : null};
    },
    viewBbox,
    requestBbox,
    requestMap,
    /** No request waiting for its debounce or in flight. */
    idle: () => state.timer === 0 && state.requests.every((r) => r.status !== 'pending'),
    decode,
};

start();
