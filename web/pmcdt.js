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
import {RangeDecoder, models, UINT_SLOTS, SINT_SLOTS} from './src/rangecoder.js';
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

function parseHeader(payload) {
    let h;
    try {
        h = JSON.parse(utf8.decode(payload));
    } catch (e) {
        throw new StreamError('HEAD', `not a valid header (${e.message})`);
    }
    const ok = h !== null && typeof h === 'object' && PROFILES.includes(h.profile) &&
        h.counts !== null && typeof h.counts === 'object' &&
        COUNT_KEYS.every((k) => Number.isSafeInteger(h.counts[k]) && h.counts[k] >= 0) &&
        h.grid !== null && typeof h.grid === 'object' &&
        Array.isArray(h.grid.origin) && h.grid.origin.length === 2 &&
        Array.isArray(h.grid.scale) && h.grid.scale.length === 2 &&
        [...h.grid.origin, ...h.grid.scale].every((v) => typeof v === 'number') &&
        (h.grid.crs === null || typeof h.grid.crs === 'string');
    require('HEAD', ok, 'missing or invalid field');
    return h;
}

// ---------------------------------------------------------------- compact profile

const MAG_CLASSES = 16;

function magClass(v) {
    const a = Math.abs(v);
    if (a === 0) return 0;
    const bits = a >= 2 ** 31 ? 32 : 32 - Math.clz32(a); // |v| < 2^34; classes cap at 15 anyway
    return bits < 15 ? bits : 15;
}

const sign3 = (v) => (v > 0 ? 2 : v < 0 ? 0 : 1);

/** Section 5.1: nodes as delta-coded coordinates and a Steiner flag each. */
function decodeNodesCompact(payload, n) {
    const rc = new RangeDecoder(payload, 'NODE');
    const FX = models(UINT_SLOTS), FY = models(UINT_SLOTS), ST = models(2);
    const DX = models(3 * MAG_CLASSES * SINT_SLOTS), DY = models(3 * MAG_CLASSES * SINT_SLOTS);
    const X = new Float64Array(n), Y = new Float64Array(n), steiner = new Uint8Array(n);
    let px = 0, py = 0, pdx = 0, pdy = 0, pst = 0;
    for (let k = 0; k < n; k++) {
        const st = rc.bit(ST, pst);
        let x, y;
        if (k === 0) {
            x = rc.uint(FX, 0);
            y = rc.uint(FY, 0);
        } else {
            const dx = rc.sint(DX, (3 * magClass(pdx) + sign3(pdx)) * SINT_SLOTS);
            const dy = rc.sint(DY, (3 * magClass(dx) + sign3(pdy)) * SINT_SLOTS);
            x = px + dx;
            y = py + dy;
            pdx = dx;
            pdy = dy;
        }
        X[k] = x;
        Y[k] = y;
        steiner[k] = st;
        px = x;
        py = y;
        pst = st;
    }
    rc.finish('nodes');
    return {X, Y, steiner};
}

/** Section 5.2: one bit per sorted edge, in the context of the degrees so far. */
function decodeEdgeBitsCompact(payload, edges, steiner, n) {
    const rc = new RangeDecoder(payload, 'EDGE');
    const EB = models(96);
    const E = edges.length / 2, deg = new Uint8Array(n), bits = new Uint8Array(E);
    for (let e = 0; e < E; e++) {
        const a = edges[2 * e], b = edges[2 * e + 1];
        const da = deg[a] < 3 ? deg[a] : 3, db = deg[b] < 2 ? deg[b] : 2;
        const ctx = ((((a + 1 === b ? 1 : 0) * 4 + da) * 3 + db) * 2 + steiner[a]) * 2 + steiner[b];
        const bit = rc.bit(EB, ctx);
        bits[e] = bit;
        if (bit) {
            if (deg[a] < 255) deg[a]++;
            if (deg[b] < 255) deg[b]++;
        }
    }
    rc.finish('edge bits');
    return bits;
}

/** Section 5.3: the feature of every region, -1 for none. */
function decodeFacesCompact(payload, nRegions) {
    const rc = new RangeDecoder(payload, 'FACE');
    const NEW = models(3), NONE = models(3), IDX = models(UINT_SLOTS);
    const out = new Int32Array(nRegions);
    let seen = 0, prev = 0;
    for (let r = 0; r < nRegions; r++) {
        let kind = 0;
        if (!rc.bit(NEW, prev)) kind = rc.bit(NONE, prev) ? 1 : 2;
        let f = kind === 0 ? seen++ : -1;
        if (kind === 2) {
            f = rc.uint(IDX, 0);
            require('FACE', f < seen, `regions: region ${r} refers to feature ${f} before it appeared`);
        }
        out[r] = f;
        prev = kind;
    }
    rc.finish('regions');
    return out;
}

// ---------------------------------------------------------------- paper profile

function decodeNodesPaper(raw, n, nOriginal) {
    require('NODE', raw.length === 8 * n, `${raw.length} bytes for ${n} nodes`);
    const v = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    const X = new Float64Array(n), Y = new Float64Array(n), steiner = new Uint8Array(n);
    for (let k = 0; k < n; k++) {
        X[k] = v.getUint32(8 * k, true);
        Y[k] = v.getUint32(8 * k + 4, true);
        steiner[k] = k >= nOriginal ? 1 : 0;
    }
    return {X, Y, steiner};
}

function decodeEdgeBitsPaper(raw, E) {
    require('EDGE', raw.length === Math.ceil(E / 8), 'bitmap length differs from the edges');
    const bits = new Uint8Array(E);
    for (let e = 0; e < E; e++) bits[e] = (raw[e >> 3] >> (7 - (e & 7))) & 1;
    for (let e = E; e < 8 * raw.length; e++) {
        require('EDGE', ((raw[e >> 3] >> (7 - (e & 7))) & 1) === 0, 'nonzero padding bits');
    }
    return bits;
}

// Triangle strictly containing (x3 / 3, y3 / 3), exactly (seeds that are not
// 3 x a centroid).  BigInt: seeds are arbitrary 64-bit integers.
function locateSeed(X, Y, tri, x3, y3) {
    let found = -1, count = 0;
    const side = (u, v) => {
        const ux = 3n * BigInt(X[u]), uy = 3n * BigInt(Y[u]), vx = 3n * BigInt(X[v]), vy = 3n * BigInt(Y[v]);
        return (vx - ux) * (y3 - uy) - (vy - uy) * (x3 - ux);
    };
    for (let t = 0; t < tri.length / 3; t++) {
        const a = tri[3 * t], b = tri[3 * t + 1], c = tri[3 * t + 2];
        if (side(a, b) > 0n && side(b, c) > 0n && side(c, a) > 0n) {
            found = t;
            count++;
        }
    }
    require('FACE', count === 1, `seed (${x3}/3, ${y3}/3) is not strictly inside a triangle`);
    return found;
}

function decodeFacesPaper(raw, X, Y, tri, region, nRegions) {
    const SEED = 20; // i64 sx, i64 sy, i32 feature
    require('FACE', raw.length % SEED === 0, 'truncated seed list');
    const v = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    const M = tri.length / 3;
    // Seeds of the reference encoder are vertex sums of a triangle: look them up.
    const lookup = new Map();
    for (let t = 0; t < M; t++) {
        const a = tri[3 * t], b = tri[3 * t + 1], c = tri[3 * t + 2];
        const key = `${X[a] + X[b] + X[c]},${Y[a] + Y[b] + Y[c]}`;
        if (!lookup.has(key)) lookup.set(key, t);
    }
    const rfeat = new Int32Array(nRegions).fill(-1);
    for (let s = 0; s < raw.length / SEED; s++) {
        const sx = v.getBigInt64(SEED * s, true), sy = v.getBigInt64(SEED * s + 8, true);
        const f = v.getInt32(SEED * s + 16, true);
        let t = lookup.get(`${sx},${sy}`);
        if (t === undefined) t = locateSeed(X, Y, tri, sx, sy);
        const r = region[t];
        require('FACE', rfeat[r] === -1 || rfeat[r] === f, `two seeds in one face (${rfeat[r]} and ${f})`);
        require('FACE', f >= 0, 'negative feature index in a seed');
        rfeat[r] = f;
    }
    return rfeat;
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
 *   features: {id: *, properties: object}[]}>}
 *   `points`: grid coordinates x0, y0, x1, y1, ... (node ids are stream
 *   positions); `steiner[k]` = 1 for Steiner points; `triangles`: 3 node ids
 *   per triangle, counter-clockwise; `halfedges`: twin half-edge or -1 on the
 *   hull; `triangleFace`: feature index per triangle or -1; `edges`: sorted
 *   (from, to) pairs, from < to; `edgeIsMap`: 1 on map edges; `faces`: the
 *   feature index of each region (-1: none); `features[f]`: id and properties.
 * @throws {StreamError} naming the section when the stream is corrupt,
 *   truncated, foreign, inconsistent, or constrained (not supported yet).
 *
 * @example
 * const map = await decode(bytes);
 * map.triangles.length / 3 === map.header.counts.triangles;  // true
 */
export async function decode(data) {
    const bytes = data instanceof ArrayBuffer ? new Uint8Array(data)
        : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const s = unpack(bytes);
    const header = parseHeader(s.HEAD);
    const c = header.counts, profile = header.profile, n = c.nodes;

    // Nodes.
    const nodes = profile === 'compact' ? decodeNodesCompact(s.NODE, n)
        : decodeNodesPaper(await inflate('NODE', s.NODE), n, c.original);
    const {X, Y, steiner} = nodes;
    let nOriginal = 0;
    for (let k = 0; k < n; k++) nOriginal += steiner[k] ? 0 : 1;
    require('NODE', nOriginal === c.original, `${nOriginal} original nodes, the header says ${c.original}`);

    // Constraints.
    const cons = await inflate('CONS', s.CONS);
    require('CONS', cons.length === 8 * c.constraints, 'constraint count differs from the header');
    const cv = new DataView(cons.buffer, cons.byteOffset, cons.byteLength);
    for (let i = 0; i < 2 * c.constraints; i++) {
        require('CONS', cv.getUint32(4 * i, true) < n, 'constraint refers to a node that does not exist');
    }
    require('CONS', c.constraints === 0, 'constrained streams not supported by this decoder yet');

    // The canonical triangulation.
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
    const M = triangles.length / 3;
    require('NODE', M === c.triangles, `the triangulation has ${M} triangles, the header says ${c.triangles}`);
    const {edges, heEdge} = sortedEdges(triangles, halfedges, n);
    const E = edges.length / 2;
    require('EDGE', E === c.edges, `the triangulation has ${E} edges, the header says ${c.edges}`);

    // Edge bits and regions.
    const bits = profile === 'compact' ? decodeEdgeBitsCompact(s.EDGE, edges, steiner, n)
        : decodeEdgeBitsPaper(await inflate('EDGE', s.EDGE), E);
    let K = 0;
    for (let e = 0; e < E; e++) K += bits[e];
    require('EDGE', K === c.map_edges, `${K} map edges, the header says ${c.map_edges}`);
    const {region, count: R} = labelRegions(triangles, halfedges, heEdge, bits, n);
    require('FACE', R === c.regions, `${R} regions, the header says ${c.regions}`);

    // Faces.
    const faces = profile === 'compact' ? decodeFacesCompact(s.FACE, R)
        : decodeFacesPaper(await inflate('FACE', s.FACE), X, Y, triangles, region, R);
    let maxFeature = -1;
    for (let r = 0; r < R; r++) if (faces[r] > maxFeature) maxFeature = faces[r];
    require('FACE', maxFeature < c.features, 'a face refers to a feature that does not exist');
    const triangleFace = new Int32Array(M);
    for (let t = 0; t < M; t++) triangleFace[t] = faces[region[t]];

    // Attributes.
    let features;
    try {
        const attrs = JSON.parse(utf8.decode(await inflate('ATTR', s.ATTR)));
        features = attrs.features;
        if (!Array.isArray(features)) throw new Error('"features" is not a list');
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
        triangleRegion: region, triangleFace, edges, edgeIsMap: bits, faces, features,
    };
}

/**
 * CRS coordinates of grid point (i, j) under a header's grid.
 * @returns {[number, number]}
 */
export function gridToCrs(grid, i, j) {
    return [grid.origin[0] + i * grid.scale[0], grid.origin[1] + j * grid.scale[1]];
}
