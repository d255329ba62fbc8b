// Decoder of the .pmcdt planar-map stream, version 2.x (2.0 to 2.4), written from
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

import {unpack, inflate, version, MAX_INFLATED} from './src/container.js';
import {parseHeader, checkLengths, MAX_NODES} from './src/header.js';
import {readAttributeText, parseTable} from './src/attributes.js';
import {StreamError, require} from './src/errors.js';
import {delaunayMesh, constrainMesh} from './src/canonical.js';
import {decodeNodesCompact, decodeEdgeBitsCompact, decodeFacesCompact, decodeConstraintsCompact}
    from './src/compact.js';
import {decodeNodesPaper, decodeEdgeBitsPaper, decodeFacesPaper} from './src/paper.js';
import {sortedEdges, halfedgeBits, labelRegions} from './src/regions.js';
import {isProgressive, decodeProgressive} from './src/progressive.js';

export {StreamError};
export {delaunay} from './src/delaunay.js';
export {crc32} from './src/container.js';

export {PROFILES, parseHeader} from './src/header.js';
export {openProgressive, decodeProgressive, isProgressive} from './src/progressive.js';
export const MEDIA_TYPE = 'application/vnd.pmcdt';
const GRID_LIMIT = 2 ** 30;

// ---------------------------------------------------------------- decode

/**
 * Decode a .pmcdt stream.
 *
 * @param {ArrayBuffer | ArrayBufferView} data  the whole stream
 * @param {{maxNodes?: number, maxInflated?: number, timings?: Object<string, number>}} [limits]
 *   this decoder's resource limits (the most nodes, the most bytes a section inflates to): a
 *   stream beyond them is rejected before anything is allocated; `timings`, for profiling:
 *   the milliseconds of each stage are added to it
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
export async function decode(data, limits = {}) {
    return decodeSync(data, limits);
}

/** `decode`, synchronously: the same map, or the same StreamError thrown. */
export function decodeSync(data, {maxNodes = MAX_NODES, maxInflated = MAX_INFLATED, timings = null} = {}) {
    let t0 = timings ? performance.now() : 0;
    const lap = (stage) => { // milliseconds per stage into `timings`, for profiling
        if (!timings) return;
        const t = performance.now();
        timings[stage] = (timings[stage] ?? 0) + t - t0;
        t0 = t;
    };
    const bytes = data instanceof ArrayBuffer ? new Uint8Array(data)
        : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    // A progressive stream (docs/format.md section 10, since 2.3): its finest level held.
    if (isProgressive(bytes)) return decodeProgressive(bytes, {maxNodes, maxInflated});
    const s = unpack(bytes);
    const minor = version(bytes)[1];
    const header = parseHeader(s.HEAD);
    const c = header.counts, profile = header.profile, n = c.nodes;
    checkLengths(c, s, profile, maxNodes);
    const limit = maxInflated;

    lap('container');
    // Nodes.
    const nodes = profile === 'compact' ? decodeNodesCompact(s.NODE, n, minor)
        : decodeNodesPaper(inflate('NODE', s.NODE, {size: 8 * n, limit}), n, c.original);
    const {X, Y, steiner} = nodes;
    let nOriginal = 0;
    for (let k = 0; k < n; k++) nOriginal += steiner[k] ? 0 : 1;
    require('NODE', nOriginal === c.original, `${nOriginal} original nodes, the header says ${c.original}`);

    lap('nodes');
    // The canonical triangulation: Delaunay, then the constraints (section 4) put in.
    for (let k = 0; k < n; k++) {
        const x = X[k], y = Y[k];
        if (!(x >= 0 && x < GRID_LIMIT && y >= 0 && y < GRID_LIMIT)) {
            throw new StreamError('NODE', `the nodes do not triangulate: coordinates outside [0, 2**30) ` +
                `at node ${k} (${x}, ${y})`);
        }
    }
    const mesh = delaunayMesh(X, Y, 'NODE');
    const {triangles, halfedges, vertices} = mesh; // `vertices` kept current by `constrain`
    lap('delaunay');
    let pairs = new Uint32Array(0);
    if (c.constraints === 0) {
        require('CONS', s.CONS.length === 0, 'no constraints, yet the payload is not empty');
    } else if (profile === 'compact') {
        pairs = decodeConstraintsCompact(s.CONS, c.constraints, triangles, halfedges, n, vertices.vhe);
    } else {
        const raw = inflate('CONS', s.CONS, {size: 8 * c.constraints, limit});
        const cv = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
        pairs = new Uint32Array(2 * c.constraints);
        for (let i = 0; i < pairs.length; i++) {
            pairs[i] = cv.getUint32(4 * i, true);
            require('CONS', pairs[i] < n, 'constraint refers to a node that does not exist');
        }
        for (let i = 0; i < c.constraints; i++) {
            const a = pairs[2 * i], b = pairs[2 * i + 1];
            require('CONS', a < b, 'a constraint has from >= to');
            require('CONS', i === 0 || a > pairs[2 * i - 2] || (a === pairs[2 * i - 2] && b > pairs[2 * i - 1]),
                'constraints not in increasing order');
        }
    }
    lap('constraint decoding');
    let isCons = null; // 1 on the half-edges of the explicit constraints
    if (pairs.length) isCons = constrainMesh(X, Y, mesh, pairs, 'CONS', 'the constraints');
    lap('constraint insertion');
    const M = triangles.length / 3;
    require('NODE', M === c.triangles, `the triangulation has ${M} triangles, the header says ${c.triangles}`);
    const {edges, rep, order} = sortedEdges(triangles, halfedges, n, vertices);
    const E = edges.length / 2;
    require('EDGE', E === c.edges, `the triangulation has ${E} edges, the header says ${c.edges}`);

    lap('edges');
    // Edge bits and regions.
    const known = new Uint8Array(E);
    if (isCons) {
        let marked = 0;
        for (let e = 0; e < E; e++) marked += known[e] = isCons[rep[e]];
        require('CONS', marked === pairs.length / 2, 'an explicit constraint is not an edge of the triangulation');
    }
    let bits;
    if (profile === 'compact') {
        bits = decodeEdgeBitsCompact(s.EDGE, edges, steiner, n, known);
    } else {
        bits = decodeEdgeBitsPaper(inflate('EDGE', s.EDGE, {size: Math.ceil(E / 8), limit}), E);
    }
    lap('edge bits');
    let K = 0;
    for (let e = 0; e < E; e++) {
        K += bits[e];
        if (known[e] && !bits[e]) throw new StreamError('CONS', 'an explicit constraint is not marked as a map edge');
    }
    require('EDGE', K === c.map_edges, `${K} map edges, the header says ${c.map_edges}`);
    const {region, count: R} = labelRegions(halfedges, halfedgeBits(bits, rep, halfedges), order);
    require('FACE', R === c.regions, `${R} regions, the header says ${c.regions}`);

    lap('regions');
    // Faces.
    const faces = profile === 'compact' ? decodeFacesCompact(s.FACE, R)
        : decodeFacesPaper(inflate('FACE', s.FACE, {atMost: 20 * R, limit}), X, Y, triangles, region, R);
    let maxFeature = -1;
    for (let r = 0; r < R; r++) if (faces[r] > maxFeature) maxFeature = faces[r];
    require('FACE', maxFeature < c.features, 'a face refers to a feature that does not exist');
    const triangleFace = new Int32Array(M);
    for (let t = 0; t < M; t++) triangleFace[t] = faces[region[t]];

    lap('faces');
    // Attributes.
    const {features, types: columnTypes} = parseTable(readAttributeText(s.ATTR, minor, limit));
    require('ATTR', features.length === c.features,
        `${features.length} features, the header says ${c.features}`);

    lap('attributes');
    const points = new Int32Array(2 * n);
    for (let k = 0; k < n; k++) {
        points[2 * k] = X[k];
        points[2 * k + 1] = Y[k];
    }
    lap('output');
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
 * @param {{transfer?: boolean, limits?: {maxNodes?: number, maxInflated?: number}}} [options]
 *   `transfer` (default true): hand `data`'s buffer to the worker instead of copying it; the
 *   caller's buffer is then detached (empty).  `limits`: as `decode`'s.
 * @returns {Promise<object>} the map, as `decode` returns it
 *
 * @example
 * const map = await decodeInWorker(await (await fetch(url)).arrayBuffer());
 */
export function decodeInWorker(data, {transfer = true, limits = {}} = {}) {
    const w = sharedWorker();
    const id = nextId++;
    return new Promise((resolve, reject) => {
        pending.set(id, {resolve, reject});
        const buffer = data instanceof ArrayBuffer ? data : data.buffer;
        w.postMessage({id, data, limits}, transfer ? [buffer] : []);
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

/**
 * CRS coordinates of grid point (i, j) under a header's grid.
 * @returns {[number, number]}
 */
export function gridToCrs(grid, i, j) {
    return [grid.origin[0] + i * grid.scale[0], grid.origin[1] + j * grid.scale[1]];
}
