// Progressive streams (docs/format.md section 10): level 0 as a compact stream's geometry
// sections, then refinements that the decoder inserts into the canonical triangulation it
// holds, then the attributes once.  `decodeProgressive(data, {level})` gives a level as
// `decodeSync` gives a map; `openProgressive` keeps the state for `refine` (the server's
// `from=K` answers) and `apply` (one REFN payload).

import {MAGIC, crc32, readVarint} from './container.js';
import {StreamError, require} from './errors.js';
import {RANGE_DECISIONS, MAX_NODES} from './header.js';
import {RangeDecoder, models, PREFIX_SLOTS, SUFFIX_SLOTS} from './rangecoder.js';
import {delaunay} from './delaunay.js';
import {constrain} from './constrained.js';
import {sortedEdges, labelRegions} from './regions.js';
import {findEdge} from './compact.js';
import {decodeSync} from '../pmcdt.js';

const BASE_TAGS = ['HEAD', 'NODE', 'EDGE', 'CONS', 'FACE'];
const GRID_LIMIT = 2 ** 30;
const MAX_PER_EDGE = 2 ** 22;
// Contexts of section 10.3.
const C_COUNT = 0, C_ALONG = 16, C_ACROSS = 32, C_CHAINS = 48, C_LENGTH = 49, C_FX = 50, C_FY = 51;
const C_DX = 67, C_DY = 115, C_FACE = 163, N_CONTEXTS = 165;

/** Bit length of |v| capped at 15. */
function cls(v) {
    const a = Math.abs(v);
    return a === 0 ? 0 : Math.min(a >= 2 ** 31 ? 32 : 32 - Math.clz32(a), 15);
}

/** floor(p / q) for integers with |p| < 2^53, q > 0 (exact). */
function floorDiv(p, q) {
    let r = Math.floor(p / q);
    while (r * q > p) r--;
    while ((r + 1) * q <= p) r++;
    return r;
}

// ---------------------------------------------------------------- container

function sections(bytes, {prefix = false} = {}) {
    require('container', bytes.length >= 12 && MAGIC.every((b, i) => bytes[i] === b),
        'not a pmcdt stream (bad magic bytes)');
    const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const out = [];
    let pos = 12;
    for (;;) {
        if (prefix && pos === bytes.length) return out;
        require(prefix ? 'container' : 'END', pos + 8 <= bytes.length,
            `truncated: the stream ends at byte ${bytes.length} before END`);
        const tag = String.fromCharCode(...bytes.subarray(pos, pos + 4));
        const length = dv.getUint32(pos + 4, true);
        const end = pos + 8 + length;
        require(tag.trim(), end + 4 <= bytes.length, `truncated: declares ${length} bytes, the stream ends first`);
        const payload = bytes.subarray(pos + 8, end);
        require(tag.trim(), dv.getUint32(end, true) === crc32(payload, crc32(bytes.subarray(pos, pos + 4))),
            'checksum mismatch (corrupt data)');
        if (tag === 'END ' && !prefix) {
            require('END', length === 4 && dv.getUint32(pos + 8, true) === crc32(bytes.subarray(0, pos)),
                'whole-stream checksum mismatch (corrupt container)');
            require('END', end + 4 === bytes.length, `${bytes.length - end - 4} unexpected bytes after the end`);
            return out;
        }
        out.push({tag, payload, end: end + 4});
        pos = end + 4;
    }
}

function expect(found, i, tag) {
    if (i >= found.length || found[i].tag !== tag) {
        const got = i < found.length ? `'${found[i].tag}'` : 'the end';
        throw new StreamError(tag.trim(), `expected section ${i + 1} to be ${tag}, found ${got}`);
    }
    return found[i].payload;
}

function readLevels(payload) {
    const [n, pos] = readVarint(payload, 0, 'LEVS', 'the level count');
    require('LEVS', n >= 1 && n <= 64, `${n} levels (1 to 64 allowed)`);
    require('LEVS', payload.length === pos + 8 * (n - 1),
        `${payload.length} bytes, ${pos + 8 * (n - 1)} expected for ${n} levels`);
    const dv = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
    const tol = [];
    for (let k = 0; k < n - 1; k++) tol.push(dv.getFloat64(pos + 8 * k, true));
    const ok = tol.every((t, k) => Number.isFinite(t) && t > 0 && (k === 0 || tol[k - 1] > t));
    require('LEVS', ok, `the tolerances ${tol} are not positive and strictly decreasing`);
    return [...tol, 0];
}

function section(tag, payload) {
    const out = new Uint8Array(12 + payload.length);
    for (let i = 0; i < 4; i++) out[i] = tag.charCodeAt(i);
    const dv = new DataView(out.buffer);
    dv.setUint32(4, payload.length, true);
    out.set(payload, 8);
    dv.setUint32(8 + payload.length, crc32(payload, crc32(out.subarray(0, 4))), true);
    return out;
}

function concat(parts) {
    const out = new Uint8Array(parts.reduce((s, p) => s + p.length, 0));
    let pos = 0;
    for (const p of parts) {
        out.set(p, pos);
        pos += p.length;
    }
    return out;
}

/** A zlib stream of stored blocks (what a placeholder ATTR needs; no compression). */
function zlibStored(data) {
    const blocks = [Uint8Array.of(0x78, 0x01)];
    for (let i = 0; i === 0 || i < data.length; i += 65535) {
        const chunk = data.subarray(i, i + 65535), last = i + 65535 >= data.length ? 1 : 0;
        blocks.push(Uint8Array.of(last, chunk.length & 255, chunk.length >> 8,
            ~chunk.length & 255, (~chunk.length >> 8) & 255), chunk);
    }
    let a = 1, b = 0;
    for (const x of data) {
        a = (a + x) % 65521;
        b = (b + a) % 65521;
    }
    blocks.push(Uint8Array.of(b >> 8, b & 255, a >> 8, a & 255));
    return concat(blocks);
}

function varint(v) {
    const out = [];
    do {
        out.push((v % 128) | (v >= 128 ? 128 : 0));
        v = Math.floor(v / 128);
    } while (v > 0);
    return Uint8Array.from(out);
}

/** Level 0 through the single-level decoder: its sections, the ATTR given or placeholders. */
function decodeBase(base, attr, features, limits) {
    if (attr === null) {
        const rows = Array.from({length: features}, (_, k) => ({id: k, properties: {}}));
        const text = new TextEncoder().encode(JSON.stringify({features: rows}));
        attr = concat([varint(text.length), zlibStored(text)]);
    }
    const head = concat([MAGIC, Uint8Array.of(2, 0, 2, 0), ...BASE_TAGS.map((t) => section(t, base[t])),
        section('ATTR', attr)]);
    const crc = new Uint8Array(4);
    new DataView(crc.buffer).setUint32(0, crc32(head), true);
    const d = decodeSync(concat([head, section('END ', crc)]), limits);
    require('HEAD', d.profile === 'compact', 'a progressive stream is compact');
    require('NODE', d.steiner.every((s) => s === 0), 'a progressive stream has no Steiner points');
    return d;
}

// ---------------------------------------------------------------- the decoder's state

class Symbols {
    constructor(payload) {
        this.rc = new RangeDecoder(payload, 'REFN');
        this.m = models(N_CONTEXTS * (2 + PREFIX_SLOTS) + SUFFIX_SLOTS);
        this.budget = RANGE_DECISIONS * payload.length;
        this.used = 0;
    }

    room(k) {
        return this.used + k <= this.budget;
    }

    /** One symbol per context of `ctx` (an array), the payload's room checked first. */
    get(ctx, what) {
        this.used += ctx.length;
        require('REFN', this.used <= this.budget,
            `more symbols (${what}) than ${Math.floor(this.budget / RANGE_DECISIONS)} bytes can hold`);
        const out = new Array(ctx.length), m = this.m, so = N_CONTEXTS * (2 + PREFIX_SLOTS);
        for (let i = 0; i < ctx.length; i++) {
            const c = ctx[i];
            out[i] = this.rc.sintWith(m, 2 * c, m, 2 * N_CONTEXTS + PREFIX_SLOTS * c, m, so);
            if (this.rc.pos > this.rc.data.length) throw new StreamError('REFN', `${what}: payload read past its end`);
        }
        return out;
    }
}

/** The level's triangulation: Delaunay, then its map edges that are not Delaunay edges forced in. */
function triangulate(X, Y, segs) {
    const n = X.length;
    let mesh;
    try {
        mesh = delaunay(X, Y);
    } catch (e) {
        throw new StreamError('REFN', `the nodes do not triangulate: ${e.message}`);
    }
    const {triangles, halfedges} = mesh;
    const dt = sortedEdges(triangles, halfedges, n).edges, cons = [];
    for (let i = 0; i < segs.length; i += 2) if (findEdge(dt, segs[i], segs[i + 1]) < 0) cons.push(segs[i], segs[i + 1]);
    if (cons.length) {
        try {
            constrain(X, Y, triangles, halfedges, Uint32Array.from(cons));
        } catch (e) {
            throw new StreamError('REFN', `the map edges do not fit the nodes: ${e.message}`);
        }
    }
    const {edges, heEdge} = sortedEdges(triangles, halfedges, n);
    const bits = new Uint8Array(edges.length / 2);
    let K = 0;
    for (let i = 0; i < segs.length; i += 2) {
        const e = findEdge(edges, segs[i], segs[i + 1]);
        if (e >= 0) {
            bits[e] = 1;
            K++;
        }
    }
    require('REFN', K === segs.length / 2, 'a map edge passes through a node (it is not an edge of the triangulation)');
    const {region, count} = labelRegions(triangles, halfedges, heEdge, bits, n);
    return {triangles, halfedges, edges, bits, region, count};
}

/** Directed half-edge a -> b to its triangle (a Map over a * n + b). */
function halfedgeMap(tri, n) {
    const m = new Map();
    for (let e = 0; e < tri.length; e++) {
        const a = tri[e], b = tri[e % 3 === 2 ? e - 2 : e + 1];
        m.set(a * n + b, (e / 3) | 0);
    }
    return m;
}

/** Apply one refinement (section 10.3) to a level state; returns the finer level's. */
export function refine(st, payload, nFeatures, maxNodes = MAX_NODES) {
    const rd = new Symbols(payload);
    const {X, Y, segs} = st;
    const n = X.length, S = segs.length / 2;
    // 1. Nodes coming back on the edges.
    const major = new Uint8Array(S), len = new Array(S), ctx = new Array(S);
    for (let s = 0; s < S; s++) {
        const a = segs[2 * s], b = segs[2 * s + 1], dx = X[b] - X[a], dy = Y[b] - Y[a];
        major[s] = Math.abs(dx) >= Math.abs(dy) ? 0 : 1;
        len[s] = Math.abs(major[s] === 0 ? dx : dy);
        ctx[s] = C_COUNT + cls(len[s]);
    }
    const count = rd.get(ctx, 'counts');
    let total = 0;
    for (const c of count) {
        require('REFN', c >= 0 && c <= MAX_PER_EDGE, `a vertex count outside 0 to ${MAX_PER_EDGE} on one edge`);
        total += c;
    }
    require('REFN', rd.room(2 * total), 'more inserted nodes than the payload can hold');
    require('REFN', n + total <= maxNodes, `${n + total} nodes, beyond this decoder's limit of ${maxNodes} (max_nodes)`);
    const octx = [];
    for (let s = 0; s < S; s++) {
        const sp = Math.floor(len[s] / (count[s] + 1));
        for (let i = 0; i < count[s]; i++) octx.push(C_ALONG + cls(sp), C_ACROSS + cls(sp));
    }
    const off = rd.get(octx, 'inserted nodes');
    const NX = Array.from(X), NY = Array.from(Y);
    const paths = [];  // per edge: its node path
    let q = 0;
    for (let s = 0; s < S; s++) {
        const a = segs[2 * s], b = segs[2 * s + 1], c = count[s], L = len[s], c1 = c + 1;
        const A = [X[a], Y[a]], D = [X[b] - X[a], Y[b] - Y[a]], m = major[s], o = 1 - m;
        const step = Math.sign(D[m]);
        const path = [a];
        for (let i = 1; i <= c; i++, q++) {
            const t = off[2 * q] + floorDiv(i * L, c1);
            const pm = A[m] + step * t;
            require('REFN', pm >= 0 && pm < GRID_LIMIT, 'an inserted node is off the grid');
            const r = (2n * BigInt(t) * BigInt(D[o]) + BigInt(L)), d2 = 2n * BigInt(L);
            const fl = r >= 0n ? r / d2 : -((-r + d2 - 1n) / d2);
            const pn = A[o] + Number(fl) + off[2 * q + 1];
            require('REFN', pn >= 0 && pn < GRID_LIMIT, 'an inserted node is off the grid');
            const p = [0, 0];
            p[m] = pm;
            p[o] = pn;
            path.push(NX.length);
            NX.push(p[0]);
            NY.push(p[1]);
        }
        path.push(b);
        paths.push(path);
    }
    const where = new Map();  // "x,y" -> node (x * 2^30 + y would not be exact)
    for (let k = 0; k < NX.length; k++) {
        const kk = `${NX[k]},${NY[k]}`;
        require('REFN', !where.has(kk), 'an inserted node is already a node');
        where.set(kk, k);
    }
    // 2. Chains coming back.
    const g = rd.get([C_CHAINS], 'chain count')[0];
    require('REFN', g >= 0, 'a negative chain count');
    const lens = rd.get(new Array(g).fill(C_LENGTH), 'chain lengths').map((v) => v + 2);
    let T = 0;
    for (const l of lens) {
        require('REFN', l >= 2, 'a chain of fewer than 2 points');
        T += l;
    }
    require('REFN', rd.room(2 * T), 'more chain points than the payload can hold');
    const first = new Uint8Array(T);
    for (let j = 0, p = 0; j < g; p += lens[j], j++) first[p] = 1;
    const pts = [], cid = new Array(T), one = [0];
    let cx = 0, cy = 0, pdx = 0, pdy = 0;
    for (let j = 0; j < T; j++) {
        let dx, dy;
        if (first[j]) {
            one[0] = C_FX;
            dx = rd.get(one, 'chain x')[0];
            one[0] = C_FY + cls(dx);
            dy = rd.get(one, 'chain y')[0];
            pdx = pdy = 0;
        } else {
            one[0] = C_DX + 3 * cls(pdx) + Math.sign(pdx) + 1;
            dx = rd.get(one, 'chain x')[0];
            one[0] = C_DY + 3 * cls(dx) + Math.sign(pdy) + 1;
            dy = rd.get(one, 'chain y')[0];
            pdx = dx;
            pdy = dy;
        }
        cx += dx;
        cy += dy;
        require('REFN', cx >= 0 && cx < GRID_LIMIT && cy >= 0 && cy < GRID_LIMIT, 'a chain point is off the grid');
        pts.push([cx, cy]);
    }
    for (let j = 0; j < T; j++) {
        const kk = `${pts[j][0]},${pts[j][1]}`;
        let id = where.get(kk);
        if (id === undefined) {
            id = NX.length;
            NX.push(pts[j][0]);
            NY.push(pts[j][1]);
            where.set(kk, id);
        }
        cid[j] = id;
    }
    require('REFN', NX.length <= maxNodes, `${NX.length} nodes, beyond this decoder's limit of ${maxNodes} (max_nodes)`);
    // 3. The finer level's edges.
    const pairs = [];  // [from, to, owner edge or -1]
    for (let s = 0; s < S; s++) {
        const p = paths[s];
        for (let i = 0; i + 1 < p.length; i++) pairs.push([p[i], p[i + 1], s]);
    }
    const oldPieces = pairs.length;
    for (let j = 0, p = 0; j < g; p += lens[j], j++) {
        for (let i = p; i + 1 < p + lens[j]; i++) {
            require('REFN', cid[i] !== cid[i + 1], 'a chain repeats a point');
            pairs.push([cid[i], cid[i + 1], -1]);
        }
    }
    const N = NX.length;
    const und = pairs.map(([a, b]) => (a < b ? [a, b] : [b, a])).sort((u, v) => u[0] - v[0] || u[1] - v[1]);
    for (let i = 1; i < und.length; i++) {
        require('REFN', und[i][0] !== und[i - 1][0] || und[i][1] !== und[i - 1][1], 'a map edge appears twice');
    }
    const newSegs = Int32Array.from(und.flat());
    const X2 = Int32Array.from(NX), Y2 = Int32Array.from(NY);
    const tr = triangulate(X2, Y2, newSegs);
    // 4. Faces, predicted from the sides of the coarser level's edges.
    const h1 = halfedgeMap(st.triangles, n), h2 = halfedgeMap(tr.triangles, N);
    const side = (a, b) => {
        const t = h1.get(a * n + b);
        return t === undefined ? -1 : st.triangleFace[t];
    };
    const best = new Array(tr.count).fill(Infinity), pred = new Array(tr.count).fill(-1);
    for (let i = 0; i < oldPieces; i++) {
        const [p, qq, s] = pairs[i], a = segs[2 * s], b = segs[2 * s + 1];
        for (const [u, v, lab] of [[p, qq, side(a, b)], [qq, p, side(b, a)]]) {
            const t = h2.get(u * N + v);
            if (t === undefined) continue;
            const r = tr.region[t], k = u * N + v;
            if (k < best[r]) {
                best[r] = k;
                pred[r] = lab;
            }
        }
    }
    const has = best.map((b) => (b < Infinity ? 1 : 0));
    const sym = rd.get(has.map((h) => C_FACE + h), 'faces');
    let seen = st.seen;
    const rfeat = new Int32Array(tr.count);
    for (let r = 0; r < tr.count; r++) {
        const s = sym[r];
        require('REFN', s >= 0, 'a negative face symbol');
        require('REFN', s !== 0 || has[r] === 1, 'a face without prediction keeps it');
        if (s === 0) rfeat[r] = pred[r];
        else if (s === 1) rfeat[r] = seen++;
        else if (s === 2) rfeat[r] = -1;
        else {
            require('REFN', s - 3 < seen, 'a face names a feature not yet numbered');
            rfeat[r] = s - 3;
        }
    }
    require('REFN', seen <= nFeatures, `${seen} features, the header says ${nFeatures}`);
    const triangleFace = new Int32Array(tr.triangles.length / 3);
    for (let t = 0; t < triangleFace.length; t++) triangleFace[t] = rfeat[tr.region[t]];
    return {X: X2, Y: Y2, segs: newSegs, triangles: tr.triangles, halfedges: tr.halfedges, edges: tr.edges,
        bits: tr.bits, region: tr.region, faces: rfeat, triangleFace, seen};
}

// ---------------------------------------------------------------- the API

function toBytes(data) {
    return data instanceof ArrayBuffer ? new Uint8Array(data) : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
}

/** Whether `data` is a progressive stream (minor version 3 or more). */
export function isProgressive(data) {
    const b = toBytes(data);
    return b.length >= 12 && MAGIC.every((x, i) => b[i] === x) && b[8] + 256 * b[9] === 2 && b[10] + 256 * b[11] >= 3;
}

/**
 * A progressive stream opened up to a level: `.map()` is that level as `decodeSync` gives a
 * map, `.refine(bytes)` applies a refinement stream (`map?from=K`), `.apply(payload)` one REFN.
 */
export class ProgressiveMap {
    constructor(base, tolerances, pending, baseCrc, maxNodes) {
        this.base = base;
        this.tolerances = tolerances;
        this.pending = pending;
        this.baseCrc = baseCrc;
        this.maxNodes = maxNodes;
        this.level = 0;
        const segs = [];
        for (let e = 0; e < base.edgeIsMap.length; e++) if (base.edgeIsMap[e]) segs.push(base.edges[2 * e], base.edges[2 * e + 1]);
        const n = base.points.length / 2;
        const X = new Int32Array(n), Y = new Int32Array(n);
        for (let k = 0; k < n; k++) {
            X[k] = base.points[2 * k];
            Y[k] = base.points[2 * k + 1];
        }
        let seen = 0;
        for (const f of base.faces) seen = Math.max(seen, f + 1);
        this.state = {X, Y, segs: Int32Array.from(segs), triangles: base.triangles, halfedges: base.halfedges,
            edges: base.edges, bits: base.edgeIsMap, region: base.triangleRegion, faces: base.faces,
            triangleFace: base.triangleFace, seen};
    }

    apply(payload) {
        require('REFN', this.level + 1 < this.tolerances.length, `a refinement beyond the last level (${this.level})`);
        this.state = refine(this.state, payload, this.base.header.counts.features, this.maxNodes);
        this.level++;
    }

    refine(data) {
        const found = sections(toBytes(data));
        const base = expect(found, 0, 'BASE');
        const [k, pos] = readVarint(base, 0, 'BASE', 'the level');
        require('BASE', base.length === pos + 4, 'not a level and a CRC');
        const crc = new DataView(base.buffer, base.byteOffset + pos, 4).getUint32(0, true);
        require('BASE', crc === this.baseCrc, 'the refinements are of another stream');
        require('BASE', k === this.level, `the refinements start at level ${k}, this map is at level ${this.level}`);
        for (let i = 1; i < found.length; i++) this.apply(expect(found, i, 'REFN'));
    }

    /** The current level, in the shape of `decodeSync`'s result (plus `level`, `tolerance`). */
    map() {
        const s = this.state, n = s.X.length, points = new Int32Array(2 * n);
        for (let k = 0; k < n; k++) {
            points[2 * k] = s.X[k];
            points[2 * k + 1] = s.Y[k];
        }
        return {...this.base, points, steiner: new Uint8Array(n), nOriginal: n, triangles: s.triangles,
            halfedges: s.halfedges, triangleRegion: s.region, triangleFace: s.triangleFace, edges: s.edges,
            edgeIsMap: s.bits, faces: s.faces, level: this.level, tolerance: this.tolerances[this.level]};
    }
}

/**
 * Open a progressive stream (or, with `prefix`, its first bytes up to a level's end) and apply
 * its refinements up to `level` (default: all it holds).
 */
export function openProgressive(data, {level, prefix = false, maxNodes = MAX_NODES, maxInflated} = {}) {
    const bytes = toBytes(data);
    const found = sections(bytes, {prefix});
    const base = {};
    BASE_TAGS.forEach((t, i) => { base[t] = expect(found, i, t); });
    const tolerances = readLevels(expect(found, 5, 'LEVS'));
    const refs = [];
    let i = 6;
    while (i < found.length && found[i].tag === 'REFN') refs.push(found[i++].payload);
    require('REFN', refs.length <= tolerances.length - 1,
        `${refs.length} refinements, the level table has ${tolerances.length} levels`);
    let attr = null;
    if (!prefix) {
        attr = expect(found, i, 'ATTR');
        require('ATTR', i + 1 === found.length, `section '${found[found.length - 1].tag}' after ATTR`);
    }
    const held = refs.length;
    const want = level === undefined ? held : level;
    if (!(want >= 0 && want <= held)) throw new RangeError(`level ${want} is not in this stream: it holds levels 0 to ${held}`);
    // The placeholder table needs the feature count before the header is parsed by decodeSync.
    const features = prefix ? featureCount(base.HEAD) : 0;
    const limits = maxInflated === undefined ? {maxNodes} : {maxNodes, maxInflated};
    const d = decodeBase(base, attr, features, limits);
    let crc = 0;
    for (const t of BASE_TAGS) crc = crc32(base[t], crc);
    crc = crc32(found[5].payload, crc);
    const pm = new ProgressiveMap(d, tolerances, refs.slice(want), crc, maxNodes);
    for (let k = 0; k < want; k++) pm.apply(refs[k]);
    return pm;
}

function featureCount(head) {
    // The last of the header's eight varints (docs/format.md section 2).
    let pos = 33;
    const [nCrs, p0] = readVarint(head, pos, 'HEAD', 'the CRS length');
    pos = p0 + (nCrs ? nCrs - 1 : 0);
    let v = 0;
    for (let k = 0; k < 8; k++) [v, pos] = readVarint(head, pos, 'HEAD', 'a count');
    return v;
}

/** Decode level `level` (default: the finest held) of a progressive stream. */
export function decodeProgressive(data, options = {}) {
    return openProgressive(data, options).map();
}
