// MapLibre GL JS adapter: a custom WebGL layer that draws a pmcdt stream's own triangles
// (no tessellation: the map arrives triangulated), coloured by feature, with picking and a
// new bbox stream for every settled view; and a `pmcdt://` protocol that turns a stream into
// GeoJSON for an ordinary GeoJSON source.  Needs no import of maplibre-gl: the protocol is
// registered on the `maplibregl` namespace the page passes in.

import {fetchMap} from '../src/fetch.js';
import {TriangleIndex} from '../src/locate.js';
import {featureRgb, isLonLat, mercatorUnit, toGeoJSON} from '../src/geometry.js';

/**
 * The URL of a collection's map for the map's current view: `base` with `bbox=` (CRS84,
 * clamped to latitudes +-85.05) set.
 * @param {string} base  e.g. "/collections/counties/map"
 * @param {{getBounds(): {getWest(): number, getSouth(): number, getEast(): number, getNorth(): number}}} map
 * @returns {string}
 */
export function viewUrl(base, map) {
    const b = map.getBounds();
    const w = Math.max(-180, b.getWest()), e = Math.min(180, b.getEast());
    const s = Math.max(-85.051129, b.getSouth()), n = Math.min(85.051129, b.getNorth());
    const u = new URL(base, globalThis.location?.href ?? 'http://localhost/');
    u.searchParams.set('bbox', [w, s, e, n].map((v) => +v.toFixed(7)).join(','));
    return u.href;
}

/**
 * Registers the `pmcdt` protocol (or `name`): a GeoJSON source whose `data` is
 * `pmcdt://host/collections/{id}/map?...` is fetched over the page's own scheme (http or
 * https), decoded (in a worker when `worker`), and handed to MapLibre as GeoJSON.
 * @param {{addProtocol: Function}} maplibregl  the maplibre-gl namespace
 * @param {{name?: string, worker?: boolean}} [options]
 */
export function addPmcdtProtocol(maplibregl, {name = 'pmcdt', worker = true} = {}) {
    maplibregl.addProtocol(name, async (params, abortController) => {
        const scheme = globalThis.location?.protocol === 'https:' ? 'https:' : 'http:';
        const url = scheme + params.url.slice(name.length + 1);
        const {map} = await fetchMap(url, {signal: abortController.signal, worker});
        return {data: toGeoJSON(map)};
    });
}

/**
 * Keeps a GeoJSON source on `pmcdt://` streams of the view: each settled view (moveend) sets
 * its data to the stream of the new bbox.  Returns a function that stops following.
 * @param {object} map  a maplibregl.Map
 * @param {string} sourceId
 * @param {string} base  the collection's map URL over http(s), e.g. "/collections/x/map"
 * @param {{name?: string}} [options]  the protocol's name
 * @returns {() => void}
 */
export function followView(map, sourceId, base, {name = 'pmcdt'} = {}) {
    const update = () => {
        const src = map.getSource(sourceId);
        if (src) src.setData(viewUrl(base, map).replace(/^https?:/, `${name}:`));
    };
    map.on('moveend', update);
    update();
    return () => map.off('moveend', update);
}

const VERTEX = `
attribute vec2 a_pos;
attribute vec4 a_color;
uniform mat4 u_matrix;
varying vec4 v_color;
void main() {
    gl_Position = u_matrix * vec4(a_pos, 0.0, 1.0);
    v_color = a_color;
}`;
const FRAGMENT = `
precision mediump float;
varying vec4 v_color;
uniform float u_opacity;
void main() {
    gl_FragColor = vec4(v_color.rgb, 1.0) * (v_color.a * u_opacity);
}`;

function compile(gl, type, source) {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`pmcdt layer shader: ${gl.getShaderInfoLog(s)}`);
    return s;
}

/**
 * A MapLibre custom layer drawing pmcdt streams: the decoded triangles of every feature in its
 * colour, the map edges as lines.  Each settled view requests `url` with the view's bbox.
 *
 * @example
 * map.addLayer(new PmcdtLayer({id: 'counties', url: '/collections/counties/map'}));
 * map.on('click', (e) => console.log(layer.pick(e.point)));
 */
export class PmcdtLayer {
    /**
     * @param {object} options
     * @param {string} options.url  the collection's map URL, without bbox
     * @param {string} [options.id]  the layer id (default "pmcdt")
     * @param {boolean} [options.bbox]  ask for the view's bbox (default true); false: the whole map once
     * @param {(feature: {id: *, properties: object}, index: number) => number[]} [options.color]
     *   [r, g, b] or [r, g, b, a] in 0..255 (default: a colour per feature id)
     * @param {number[] | null} [options.edgeColor]  map edges' [r, g, b, a]; null: none
     * @param {number} [options.opacity]  0..1 (default 1)
     * @param {boolean} [options.worker]  decode in a Web Worker (default true)
     * @param {(info: object) => void} [options.onStream]  called after each stream is drawn
     */
    constructor({url, id = 'pmcdt', bbox = true, color = (feature) => featureRgb(feature.id), edgeColor = [60, 60, 60, 255],
        opacity = 1, worker = true, onStream = null}) {
        if (!url) throw new Error('PmcdtLayer: options.url is required');
        Object.assign(this, {id, type: 'custom', renderingMode: '2d', url, bbox, color, edgeColor,
            opacity, worker, onStream});
        this.data = null; // the stream drawn: {map, index, origin, ...}
        this.stats = {streams: 0, requests: 0, last: null};
        this._seq = 0;
        this._controller = null;
        this._moveend = () => this.refresh();
    }

    onAdd(map, gl) {
        this.map = map;
        const p = gl.createProgram();
        gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, VERTEX));
        gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
        gl.linkProgram(p);
        if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`pmcdt layer: ${gl.getProgramInfoLog(p)}`);
        this.program = p;
        this.loc = {pos: gl.getAttribLocation(p, 'a_pos'), color: gl.getAttribLocation(p, 'a_color'),
            matrix: gl.getUniformLocation(p, 'u_matrix'), opacity: gl.getUniformLocation(p, 'u_opacity')};
        this.buffers = {fill: gl.createBuffer(), line: gl.createBuffer()};
        this.gl = gl;
        if (this.bbox) map.on('moveend', this._moveend);
        this.refresh();
    }

    onRemove(map, gl) {
        map.off('moveend', this._moveend);
        this._controller?.abort();
        gl.deleteBuffer(this.buffers.fill);
        gl.deleteBuffer(this.buffers.line);
        gl.deleteProgram(this.program);
        this.map = null;
    }

    /** Requests the stream of the current view (done on every settled view). */
    async refresh() {
        if (!this.map) return;
        const url = this.bbox ? viewUrl(this.url, this.map) : new URL(this.url, location.href).href;
        const seq = ++this._seq;
        this._controller?.abort();
        const controller = this._controller = new AbortController();
        this.stats.requests++;
        try {
            const {map, bytes, fetchMs, decodeMs, tResponse} = await fetchMap(url,
                {signal: controller.signal, worker: this.worker});
            if (seq !== this._seq || !this.map) return;
            const tDecoded = performance.now();
            this.setMap(map);
            this.data.timing = {url, bytes, fetchMs, tResponse, decodeMs, uploadMs: performance.now() - tDecoded};
        } catch (e) {
            if (e.name === 'AbortError') return;
            this.stats.error = String(e.message ?? e);
            console.error(`pmcdt layer ${this.id}: ${this.stats.error}`);
        }
    }

    /** Draws a decoded map (as `decode` returns it) instead of the current one. */
    setMap(map) {
        if (!isLonLat(map.grid.crs)) {
            throw new Error(`pmcdt layer ${this.id}: the stream is in ${map.grid.crs}, not lon/lat: ` +
                'serve the collection in CRS84');
        }
        const gl = this.gl, {origin, scale} = map.grid, P = map.points, T = map.triangles;
        const n = P.length / 2, M = T.length / 3;
        // Mercator unit coordinates, relative to the stream's first node (float32 stays exact
        // enough at any zoom of the stream's extent).
        const [ox, oy] = n ? mercatorUnit(origin[0] + P[0] * scale[0], origin[1] + P[1] * scale[1]) : [0, 0];
        const xy = new Float32Array(2 * n); // relative to node 0, computed in doubles
        for (let k = 0; k < n; k++) {
            const lat = Math.max(-85.051129, Math.min(85.051129, origin[1] + P[2 * k + 1] * scale[1]));
            const sin = Math.sin(lat * Math.PI / 180);
            xy[2 * k] = (origin[0] + P[2 * k] * scale[0] + 180) / 360 - ox;
            xy[2 * k + 1] = 0.5 - Math.log((1 + sin) / (1 - sin)) / (4 * Math.PI) - oy;
        }
        const rgba = new Uint32Array(map.features.length), rgba8 = new Uint8Array(rgba.buffer);
        map.features.forEach((f, k) => {
            const c = this.color(f, k);
            rgba8.set([c[0], c[1], c[2], c.length > 3 ? c[3] : 255], 4 * k);
        });
        let drawn = 0;
        for (let t = 0; t < M; t++) drawn += map.triangleFace[t] >= 0 ? 1 : 0;
        // 3 vertices per drawn triangle: x, y (float32) and RGBA (4 bytes) = 12 bytes each.
        const fill = new ArrayBuffer(36 * drawn), f32 = new Float32Array(fill), u32 = new Uint32Array(fill);
        let v = 0;
        for (let t = 0; t < M; t++) {
            const face = map.triangleFace[t];
            if (face < 0) continue;
            const c = rgba[face];
            for (let j = 0; j < 3; j++, v++) {
                const k = T[3 * t + j];
                f32[3 * v] = xy[2 * k];
                f32[3 * v + 1] = xy[2 * k + 1];
                u32[3 * v + 2] = c; // RGBA bytes in memory order
            }
        }
        const E = map.edges.length / 2, ec = this.edgeColor;
        let lines = 0;
        if (ec) for (let e = 0; e < E; e++) lines += map.edgeIsMap[e];
        const line = new ArrayBuffer(24 * lines), l32 = new Float32Array(line), l8 = new Uint8Array(line);
        v = 0;
        if (ec) {
            for (let e = 0; e < E; e++) {
                if (!map.edgeIsMap[e]) continue;
                for (let j = 0; j < 2; j++, v++) {
                    const k = map.edges[2 * e + j];
                    l32[3 * v] = xy[2 * k];
                    l32[3 * v + 1] = xy[2 * k + 1];
                    l8[12 * v + 8] = ec[0]; l8[12 * v + 9] = ec[1]; l8[12 * v + 10] = ec[2]; l8[12 * v + 11] = ec[3] ?? 255;
                }
            }
        }
        gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.fill);
        gl.bufferData(gl.ARRAY_BUFFER, fill, gl.STATIC_DRAW);
        gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.line);
        gl.bufferData(gl.ARRAY_BUFFER, line, gl.STATIC_DRAW);
        this.data = {map, ox, oy, fillVertices: 3 * drawn, lineVertices: 2 * lines, index: null, drawn: false,
            timing: null};
        this.map?.triggerRepaint();
    }

    render(gl, args) {
        const d = this.data;
        if (!d) return;
        // Mercator unit square -> clip space (MapLibre >= 5: the default projection's main matrix).
        const m = args.defaultProjectionData ? args.defaultProjectionData.mainMatrix : args;
        // u_matrix = m * translate(ox, oy): the vertices are relative to (ox, oy).
        const u = new Float32Array(16);
        for (let i = 0; i < 16; i++) u[i] = m[i];
        for (let r = 0; r < 4; r++) u[12 + r] = m[r] * d.ox + m[4 + r] * d.oy + m[12 + r];
        gl.useProgram(this.program);
        gl.uniformMatrix4fv(this.loc.matrix, false, u);
        gl.uniform1f(this.loc.opacity, this.opacity);
        gl.disable(gl.DEPTH_TEST);
        gl.disable(gl.STENCIL_TEST);
        gl.enable(gl.BLEND);
        gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
        for (const [buffer, mode, count] of [[this.buffers.fill, gl.TRIANGLES, d.fillVertices],
            [this.buffers.line, gl.LINES, d.lineVertices]]) {
            if (!count) continue;
            gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
            gl.enableVertexAttribArray(this.loc.pos);
            gl.vertexAttribPointer(this.loc.pos, 2, gl.FLOAT, false, 12, 0);
            gl.enableVertexAttribArray(this.loc.color);
            gl.vertexAttribPointer(this.loc.color, 4, gl.UNSIGNED_BYTE, true, 12, 8);
            gl.drawArrays(mode, 0, count);
        }
        if (!d.drawn) {
            d.drawn = true;
            this.stats.streams++;
            if (d.timing) d.timing.responseToFrameMs = performance.now() - d.timing.tResponse;
            this.stats.last = d.timing;
            if (this.onStream) this.onStream({...d.timing, features: d.map.features.length});
        }
    }

    /**
     * The feature under a screen point of the map (pixels from its top left), or null.
     * @param {{x: number, y: number} | [number, number]} point
     * @returns {{index: number, id: *, properties: object} | null}
     */
    pick(point) {
        const d = this.data;
        if (!d || !this.map) return null;
        const ll = this.map.unproject(point);
        return this.featureAt(ll.lng, ll.lat);
    }

    /**
     * The feature at a lon/lat point, or null.
     * @returns {{index: number, id: *, properties: object} | null}
     */
    featureAt(lon, lat) {
        const d = this.data;
        if (!d) return null;
        const m = d.map, {origin, scale} = m.grid;
        d.index ??= new TriangleIndex(m.points, m.triangles);
        const t = d.index.locate((lon - origin[0]) / scale[0], (lat - origin[1]) / scale[1]);
        const f = t >= 0 ? m.triangleFace[t] : -1;
        return f < 0 ? null : {index: f, id: m.features[f].id, properties: m.features[f].properties ?? {}};
    }
}
