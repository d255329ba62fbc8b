// Decoder of the .pmcdt planar-map stream, version 1.x, written from
// docs/format.md (normative).  An ES module for browsers and Node >= 20:
//
//   import {decode} from './pmcdt.js';
//   const map = await decode(await (await fetch(url)).arrayBuffer());
//
// The stream carries the nodes, one bit per edge of their canonical Delaunay
// triangulation, what identifies each face and the attributes; the decoder
// rebuilds the triangulation itself (exact predicates, src/delaunay.js), reads
// the bits onto its edges and numbers the regions.  A stream that fails any
// check is rejected with a StreamError naming the section; it is never decoded
// into a wrong map.  Node ids are stream positions (the Python decoder's
// `decode(data, _stream_order=True)`).

import {unpack, inflate} from './src/container.js';
import {StreamError, require} from './src/errors.js';
import {constrain} from './src/constrained.js';
import {decodeNodesCompact, decodeEdgeBitsCompact, decodeFacesCompact, decodeConstraintsCompact,
    findEdge} from './src/compact.js';
import {decodeNodesPaper, decodeEdgeBitsPaper, decodeFacesPaper} from './src/paper.js';
import {delaunay} from './src/delaunay.js';
import {sortedEdges, labelRegions} from './src/regions.js';

export {StreamError};
export {delaunay} from './src/delaunay.js';
export {crc32} from './src/container.js';

export const PROFILES = ['compact', 'paper'];
export const MEDIA_TYPE = 'application/vnd.pmcdt';
const GRID_LIMIT = 2 ** 30;
const COUNT_KEYS = ['nodes', 'original', 'triangles', 'edges', 'map_edges', 'constraints', 'regions',
    'features'];

const utf8 = new TextDecoder('utf-8', {fatal: true});

/** Section 2: the HEAD payload as {profile, grid: {origin, scale, crs}, counts}. */
export function parseHeader(payload) {
    // Section 2: u8 profile, 4 x f64 grid, varint CRS length + 1 and UTF-8 bytes, 8 varint
    // counts; nothing after.
    const bytes = payload instanceof Uint8Array ? payload : new Uint8Array(payload);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    let pos = 0;
    const take = (n) => {
        if (pos + n > bytes.length) throw new Error('truncated');
        pos += n;
        return pos - n;
    };
    const varint = () => {
        let v = 0, scale = 1, b;
        do {
            b = bytes[take(1)];
            v += (b & 0x7f) * scale;
            scale *= 128;
            if (v >= 2 ** 40) throw new Error('a count is too large');
        } while (b & 0x80);
        return v;
    };
    let h;
    try {
        const p = bytes[take(1)];
        if (p >= PROFILES.length) throw new Error(`unknown profile ${p}`);
        const at = take(32);
        const f = (k) => view.getFloat64(at + 8 * k, true);
        const nCrs = varint();
        let crs = null;
        if (nCrs > 0) {
            const start = take(nCrs - 1);
            crs = utf8.decode(bytes.subarray(start, start + nCrs - 1));
        }
        const counts = {};
        for (const k of COUNT_KEYS) counts[k] = varint();
        if (pos !== bytes.length) throw new Error(`${bytes.length - pos} bytes after the last field`);
        h = {profile: PROFILES[p], grid: {origin: [f(0), f(1)], scale: [f(2), f(3)], crs}, counts};
    } catch (e) {
        throw new StreamError('HEAD', `not a valid header (${e.message})`);
    }
    require('HEAD', h.counts.original <= h.counts.nodes, 'more original nodes than nodes');
    return h;
}

// ---------------------------------------------------------------- decode

/**
 * Decode a .pmcdt stream.
 *
 * @param {ArrayBuffer | ArrayBufferView} data  the whole stream
 * @returns {Promise<{
 *   header: object, profile: string, grid: {origin: number[], scale: number[], crs: (string|null)},
 *   points: Int32Array, steiner: Uint8Array, nOriginal: number,
 *   triangles: Int32Array, halfedges: Int32Array, triangleRegion: Int32Array, triangleFace: Int32Array,
 *   edges: Int32Array, edgeIsMap: Uint8Array, faces: Int32Array,
 *   features: {id: *, properties: object}[], columnTypes: Object<string, string>}>}
 *   `points`: grid coordinates x0, y0, x1, y1, ... (node ids are stream
 *   positions); `steiner[k]` = 1 for Steiner points; `triangles`: 3 node ids
 *   per triangle, counter-clockwise; `halfedges`: twin half-edge or -1 on the
 *   hull; `triangleFace`: feature index per triangle or -1; `edges`: sorted
 *   (from, to) pairs, from < to; `edgeIsMap`: 1 on map edges; `faces`: the
 *   feature index of each region (-1: none); `features[f]`: id and properties,
 *   the JSON values of the stream; `columnTypes[c]`: the type a column's JSON
 *   values stand for ("float": "Infinity"/"-Infinity" as text; "datetime",
 *   "date": ISO 8601 text; "bytes": hex; "int": decimal text beyond 2^53).
 * @throws {StreamError} naming the section when the stream is corrupt,
 *   truncated, foreign or inconsistent.
 *
 * @example
 * const map = await decode(bytes);
 * map.triangles.length / 3 === map.header.counts.triangles;  // true
 */
export async function decode(data) {
    return decodeSync(data);
}

/** `decode`, synchronously: the same map, or the same StreamError thrown. */
export function decodeSync(data) {
    const bytes = data instanceof ArrayBuffer ? new Uint8Array(data)
        : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const s = unpack(bytes);
    const header = parseHeader(s.HEAD);
    const c = header.counts, profile = header.profile, n = c.nodes;

    // Nodes.
    const nodes = profile === 'compact' ? decodeNodesCompact(s.NODE, n)
        : decodeNodesPaper(inflate('NODE', s.NODE), n, c.original);
    const {X, Y, steiner} = nodes;
    let nOriginal = 0;
    for (let k = 0; k < n; k++) nOriginal += steiner[k] ? 0 : 1;
    require('NODE', nOriginal === c.original, `${nOriginal} original nodes, the header says ${c.original}`);

    // The canonical triangulation: Delaunay, then the constraints (section 4) put in.
    for (let k = 0; k < n; k++) {
        const x = X[k], y = Y[k];
        if (!(x >= 0 && x < GRID_LIMIT && y >= 0 && y < GRID_LIMIT)) {
            throw new StreamError('NODE', `the nodes do not triangulate: coordinates outside [0, 2**30) ` +
                `at node ${k} (${x}, ${y})`);
        }
    }
    let mesh;
    try {
        mesh = delaunay(X, Y);
    } catch (e) {
        throw new StreamError('NODE', `the nodes do not triangulate: ${e.message}`);
    }
    const {triangles, halfedges} = mesh;
    let pairs = new Uint32Array(0);
    if (c.constraints === 0) {
        require('CONS', s.CONS.length === 0, 'no constraints, yet the payload is not empty');
    } else if (profile === 'compact') {
        pairs = decodeConstraintsCompact(s.CONS, c.constraints, triangles, halfedges, n);
    } else {
        const raw = inflate('CONS', s.CONS);
        require('CONS', raw.length === 8 * c.constraints, 'constraint count differs from the header');
        const cv = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
        pairs = new Uint32Array(2 * c.constraints);
        for (let i = 0; i < pairs.length; i++) {
            pairs[i] = cv.getUint32(4 * i, true);
            require('CONS', pairs[i] < n, 'constraint refers to a node that does not exist');
        }
    }
    if (pairs.length) {
        try {
            constrain(X, Y, triangles, halfedges, pairs);
        } catch (e) {
            throw new StreamError('CONS', `the constraints do not fit the nodes: ${e.message}`);
        }
    }
    const M = triangles.length / 3;
    require('NODE', M === c.triangles, `the triangulation has ${M} triangles, the header says ${c.triangles}`);
    const {edges, heEdge} = sortedEdges(triangles, halfedges, n);
    const E = edges.length / 2;
    require('EDGE', E === c.edges, `the triangulation has ${E} edges, the header says ${c.edges}`);

    // Edge bits and regions.
    const consEdge = new Int32Array(pairs.length / 2);
    for (let i = 0; i < consEdge.length; i++) {
        const a = Math.min(pairs[2 * i], pairs[2 * i + 1]), b = Math.max(pairs[2 * i], pairs[2 * i + 1]);
        consEdge[i] = findEdge(edges, a, b);
        require('CONS', consEdge[i] >= 0, 'an explicit constraint is not an edge of the triangulation');
    }
    let bits;
    if (profile === 'compact') {
        const known = new Uint8Array(E);
        for (const e of consEdge) known[e] = 1;
        bits = decodeEdgeBitsCompact(s.EDGE, edges, steiner, n, known);
    } else {
        bits = decodeEdgeBitsPaper(inflate('EDGE', s.EDGE), E);
    }
    let K = 0;
    for (let e = 0; e < E; e++) K += bits[e];
    require('EDGE', K === c.map_edges, `${K} map edges, the header says ${c.map_edges}`);
    for (const e of consEdge) require('CONS', bits[e] === 1, 'an explicit constraint is not marked as a map edge');
    const {region, count: R} = labelRegions(triangles, halfedges, heEdge, bits, n);
    require('FACE', R === c.regions, `${R} regions, the header says ${c.regions}`);

    // Faces.
    const faces = profile === 'compact' ? decodeFacesCompact(s.FACE, R)
        : decodeFacesPaper(inflate('FACE', s.FACE), X, Y, triangles, region, R);
    let maxFeature = -1;
    for (let r = 0; r < R; r++) if (faces[r] > maxFeature) maxFeature = faces[r];
    require('FACE', maxFeature < c.features, 'a face refers to a feature that does not exist');
    const triangleFace = new Int32Array(M);
    for (let t = 0; t < M; t++) triangleFace[t] = faces[region[t]];

    // Attributes.
    let features, columnTypes;
    try {
        ({features, types: columnTypes} = readAttributeTable(
            JSON.parse(utf8.decode(inflate('ATTR', s.ATTR)))));
    } catch (e) {
        if (e instanceof StreamError) throw e;
        throw new StreamError('ATTR', `not a valid attribute table (${e.message})`);
    }
    require('ATTR', features.length === c.features,
        `${features.length} features, the header says ${c.features}`);

    const points = new Int32Array(2 * n);
    for (let k = 0; k < n; k++) {
        points[2 * k] = X[k];
        points[2 * k + 1] = Y[k];
    }
    return {
        header, profile, grid: header.grid, points, steiner, nOriginal, triangles, halfedges,
        triangleRegion: region, triangleFace, edges, edgeIsMap: bits, faces, features, columnTypes,
    };
}

// ---------------------------------------------------------------- off the main thread

let worker = null, nextId = 0;
const pending = new Map();

function sharedWorker() {
    if (worker) return worker;
    worker = new Worker(new URL('./src/worker.js', import.meta.url), {type: 'module'});
    worker.onmessage = (event) => {
        const {id, map, error} = event.data;
        const p = pending.get(id);
        if (!p) return;
        pending.delete(id);
        if (!error) {
            p.resolve(map);
        } else if (error.name === 'StreamError') {
            const e = new StreamError(error.section, '');
            e.message = error.message; // the worker's message, section prefix included
            p.reject(e);
        } else {
            const e = new Error(error.message);
            e.name = error.name;
            p.reject(e);
        }
    };
    worker.onerror = (event) => { // the worker itself failed (it could not load, say)
        const e = new Error(`pmcdt decoder worker: ${event.message || 'failed to start'}`);
        for (const p of pending.values()) p.reject(e);
        pending.clear();
        worker = null;
    };
    return worker;
}

/**
 * `decode` in a module Web Worker, so that a large stream never blocks the page: the same map
 * (its typed arrays transferred back, not copied) or the same StreamError.  One worker serves
 * every call, started on the first.
 *
 * @param {ArrayBuffer | ArrayBufferView} data  the whole stream
 * @param {{transfer?: boolean}} [options]  `transfer` (default true): hand `data`'s buffer to
 *   the worker instead of copying it; the caller's buffer is then detached (empty).
 * @returns {Promise<object>} the map, as `decode` returns it
 *
 * @example
 * const map = await decodeInWorker(await (await fetch(url)).arrayBuffer());
 */
export function decodeInWorker(data, {transfer = true} = {}) {
    const w = sharedWorker();
    const id = nextId++;
    return new Promise((resolve, reject) => {
        pending.set(id, {resolve, reject});
        const buffer = data instanceof ArrayBuffer ? data : data.buffer;
        w.postMessage({id, data}, transfer ? [buffer] : []);
    });
}

/** Stops the decoder worker (a later decodeInWorker starts a new one); pending calls fail. */
export function closeWorker() {
    if (!worker) return;
    worker.terminate();
    worker = null;
    const e = new Error('pmcdt decoder worker closed');
    for (const p of pending.values()) p.reject(e);
    pending.clear();
}

/** Column types a table may name (section 7); the JSON values of any other are kept. */
const COLUMN_TYPES = new Set(['float', 'datetime', 'date', 'bytes', 'int']);

/**
 * Section 7: the attribute table, by rows (`features`) or by columns, and the types of the
 * columns whose JSON values stand for another type (kept as they are: the text of an
 * infinity, a date, bytes in hex, an integer beyond 2^53).
 * @returns {{features: object[], types: Object<string, string>}}
 */
function readAttributeTable(attrs) {
    if (attrs === null || typeof attrs !== 'object' || Array.isArray(attrs)) {
        throw new Error('the table is not an object');
    }
    const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
    if ('features' in attrs) {
        const features = attrs.features;
        if (!Array.isArray(features) || !features.every((f) => isObject(f) && 'id' in f
            && (f.properties === undefined || isObject(f.properties)))) {
            throw new Error('features must be a list of {id, properties} objects');
        }
        return {features, types: {}};
    }
    const {names, id_column: idColumn, ids, columns} = attrs;
    const keys = isObject(columns) ? Object.keys(columns) : [];
    const wanted = new Set(keys);
    if (idColumn !== null && idColumn !== undefined) wanted.add(idColumn);
    const ok = Array.isArray(names) && Array.isArray(ids) && isObject(columns)
        && names.length === wanted.size && names.every((c) => wanted.has(c))
        && !(idColumn !== null && keys.includes(idColumn))
        && keys.every((c) => Array.isArray(columns[c]) && columns[c].length === ids.length);
    if (!ok) throw new Error('inconsistent columns');
    const given = attrs.types === undefined ? {} : attrs.types;
    if (!isObject(given) || !Object.entries(given).every(([c, t]) => keys.includes(c)
        && typeof t === 'string')) {
        throw new Error('types must map column names to type names');
    }
    const types = {};
    for (const [c, t] of Object.entries(given)) if (COLUMN_TYPES.has(t)) types[c] = t;
    const features = ids.map((id, k) => {
        const properties = {};
        for (const c of names) properties[c] = c === idColumn ? id : columns[c][k];
        return {id, properties};
    });
    return {features, types};
}

/**
 * CRS coordinates of grid point (i, j) under a header's grid.
 * @returns {[number, number]}
 */
export function gridToCrs(grid, i, j) {
    return [grid.origin[0] + i * grid.scale[0], grid.origin[1] + j * grid.scale[1]];
}
