// Progressive streams (docs/format.md section 10): level 0 as a compact stream's geometry
// sections, then refinements that the decoder inserts into the canonical triangulation it
// holds, then the attributes once.  `decodeProgressive(data, {level})` gives a level as
// `decodeSync` gives a map; `openProgressive` keeps the state for `refine` (the server's
// `from=K` answers) and `apply` (one REFN payload).

import {MAGIC, crc32, readVarint} from './container.js';
import {StreamError, require} from './errors.js';
import {RANGE_DECISIONS, MAX_NODES} from './header.js';
import {RangeDecoder, models, PREFIX_SLOTS, SUFFIX_SLOTS} from './rangecoder.js';
import {delaunayMesh, constrainMesh} from './canonical.js';
import {nextHe, prevHe} from './delaunay.js';
import {inCirclePerturbed} from './predicates.js';
import {sortedEdges, halfedgeBits, labelRegions, vertexHalfedges} from './regions.js';
import {insertNodes} from './insert.js';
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

/** Level 0 through the single-level decoder: its sections, the ATTR given or placeholders, in
 * a single-level container of the version whose NODE coding the stream's (2.`minor`) has. */
function decodeBase(base, attr, features, limits, minor) {
    if (attr === null) {
        const rows = Array.from({length: features}, (_, k) => ({id: k, properties: {}}));
        const text = new TextEncoder().encode(JSON.stringify({features: rows}));
        attr = concat([varint(text.length), zlibStored(text)]);
    }
    const head = concat([MAGIC, Uint8Array.of(2, 0, minor >= 4 ? 4 : 2, 0), ...BASE_TAGS.map((t) => section(t, base[t])),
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

/** Index of edge (a, b), a < b, in a sorted edge list, or -1. */
function findEdge(edges, a, b) {
    let lo = 0, hi = edges.length / 2;
    while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (edges[2 * mid] < a || (edges[2 * mid] === a && edges[2 * mid + 1] < b)) lo = mid + 1;
        else hi = mid;
    }
    return lo < edges.length / 2 && edges[2 * lo] === a && edges[2 * lo + 1] === b ? lo : -1;
}

/**
 * The map edges in a mesh: its sorted edges (`sortedEdges`), the bit of each, and the map
 * edges that are not edges of the mesh (flattened pairs).
 */
function mapEdges(mesh, n, segs) {
    const sorted = sortedEdges(mesh.triangles, mesh.halfedges, n, mesh.vertices);
    const bits = new Uint8Array(sorted.edges.length / 2), missing = [];
    for (let i = 0; i < segs.length; i += 2) {
        const e = findEdge(sorted.edges, segs[i], segs[i + 1]);
        if (e >= 0) bits[e] = 1;
        else missing.push(segs[i], segs[i + 1]);
    }
    return {sorted, bits, missing};
}

/** A half-edge of edge a-b (either way) found in the fan of a, or -1 when a-b is no edge. */
function halfedgeOf(T, O, vhe, a, b) {
    const start = vhe[a];
    let e = start;
    do {
        if (T[nextHe(e)] === b) return e;
        const p = prevHe(e);
        if (T[p] === b) return p;
        e = O[p];
    } while (e >= 0 && e !== start);
    return -1;
}

/**
 * The map edges a mesh misses, and those it has that fail the canonical in-circle test (in a
 * constrained triangulation: there only because they are constraints), as flattened pairs.
 */
function missingAndHeld(X, Y, mesh, segs) {
    const {triangles: T, halfedges: O} = mesh, vhe = mesh.vertices.vhe, missing = [], held = [];
    for (let i = 0; i < segs.length; i += 2) {
        const e = halfedgeOf(T, O, vhe, segs[i], segs[i + 1]);
        if (e < 0) {
            missing.push(segs[i], segs[i + 1]);
        } else if (O[e] >= 0) {
            const a = T[e], b = T[nextHe(e)], c = T[prevHe(e)], d = T[prevHe(O[e])];
            if (inCirclePerturbed(X[a], Y[a], X[b], Y[b], X[c], Y[c], X[d], Y[d])) held.push(segs[i], segs[i + 1]);
        }
    }
    return {missing, held};
}

/**
 * The level's triangulation: the map edges forced into the Delaunay triangulation of its
 * nodes or, given `mesh` (`insertedMesh`: the coarser level's with the new nodes in), into
 * that.  There the missing map edges go in with those that fail the in-circle test (the rest
 * hold without being constraints, and a second look proves it; if one did not, every map
 * edge goes in): the unique constrained triangulation either way.
 */
function triangulate(X, Y, segs, mesh = null) {
    const n = X.length, force = (pairs) => constrainMesh(X, Y, mesh, Uint32Array.from(pairs), 'REFN', 'the map edges');
    let m = null;
    if (mesh === null) {
        mesh = delaunayMesh(X, Y, 'REFN');
        m = mapEdges(mesh, n, segs);
        if (m.missing.length) {
            force(m.missing);
            m = null;
        }
    } else {
        const {missing, held} = missingAndHeld(X, Y, mesh, segs);
        if (missing.length) {
            force([...missing, ...held]);
            if (missingAndHeld(X, Y, mesh, segs).missing.length) force(segs);
        }
    }
    if (m === null) m = mapEdges(mesh, n, segs);
    require('REFN', m.missing.length === 0, 'a map edge passes through a node (it is not an edge of the triangulation)');
    const {triangles, halfedges} = mesh, {edges, rep, order} = m.sorted, bits = m.bits;
    const {region, count} = labelRegions(halfedges, halfedgeBits(bits, rep, halfedges), order);
    return {triangles, halfedges, edges, bits, rep, region, count};
}

/**
 * The coarser level's triangulation with the refinement's nodes inserted (`insertNodes`): its
 * map edges stay constraints but those that get nodes back (`count[s] > 0`); a node inserted
 * on map edge s starts its walk at the node before it on the edge.  Null when the level has no
 * triangle (fewer than 3 nodes, or all on a line): the finer level is then triangulated from
 * scratch.
 */
function insertedMesh(st, X, Y, count) {
    const n = st.X.length, N = X.length;
    if (st.triangles.length === 0) return null;
    const rep = st.rep ?? sortedEdges(st.triangles, st.halfedges, n).rep;
    const cons = new Uint8Array(st.halfedges.length), freed = [];
    for (let j = 0, s = 0; j < rep.length; j++) {
        if (!st.bits[j]) continue;
        const e = rep[j], o = st.halfedges[e];
        if (count[s++] > 0) {
            freed.push(e);
        } else {
            cons[e] = 1;
            if (o >= 0) cons[o] = 1;
        }
    }
    const hint = new Int32Array(N - n).fill(-1);
    for (let s = 0, q = 0; s < count.length; s++) {
        for (let i = 0; i < count[s]; i++, q++) hint[q] = i === 0 ? st.segs[2 * s] : n + q - 1;
    }
    let mesh;
    try {
        mesh = insertNodes(X, Y, st.triangles, st.halfedges, cons, Int32Array.from(freed), hint);
    } catch (e) {
        throw new StreamError('REFN', `the inserted nodes do not fit the level: ${e.message}`);
    }
    return {...mesh, vertices: vertexHalfedges(mesh.triangles, mesh.halfedges, N)};
}

/**
 * The map edges of the finer level from its pieces (pf[k], pt[k]): pairs a < b sorted by a then
 * b (a counting sort by a, each node's few pieces sorted by b), and the piece at each place.
 */
function sortPieces(pf, pt, N) {
    const P = pf.length, start = new Int32Array(N + 1);
    for (let k = 0; k < P; k++) start[Math.min(pf[k], pt[k]) + 1]++;
    for (let v = 0; v < N; v++) start[v + 1] += start[v];
    const fill = start.slice(0, N), at = new Int32Array(P), hi = new Int32Array(P);
    for (let k = 0; k < P; k++) at[fill[Math.min(pf[k], pt[k])]++] = k;
    for (let k = 0; k < P; k++) hi[k] = Math.max(pf[k], pt[k]);
    const segs = new Int32Array(2 * P);
    for (let v = 0; v < N; v++) {
        if (start[v + 1] - start[v] > 32) {
            at.set(at.subarray(start[v], start[v + 1]).sort((x, y) => hi[x] - hi[y]), start[v]);
        }
        for (let i = start[v] + 1; i < start[v + 1]; i++) {
            const k = at[i];
            let q = i - 1;
            while (q >= start[v] && hi[at[q]] > hi[k]) at[q + 1] = at[q--];
            at[q + 1] = k;
        }
        for (let i = start[v]; i < start[v + 1]; i++) {
            require('REFN', i === start[v] || hi[at[i]] !== hi[at[i - 1]], 'a map edge appears twice');
            segs[2 * i] = v;
            segs[2 * i + 1] = hi[at[i]];
        }
    }
    return {segs, at};
}

/**
 * Node ids sorted by (x, y), to find a point by binary search: the ids from `sorted.length` on
 * are sorted and merged into `sorted` (the coarser level's order), if given.
 */
function sortedNodes(X, Y, n, sorted = new Int32Array(0)) {
    const less = (i, j) => X[i] < X[j] || (X[i] === X[j] && Y[i] < Y[j]);
    const fresh = Array.from({length: n - sorted.length}, (_, k) => sorted.length + k);
    fresh.sort((i, j) => X[i] - X[j] || Y[i] - Y[j]);
    const order = new Int32Array(n);
    for (let i = 0, j = 0, k = 0; k < n; k++) order[k] = j >= fresh.length || (i < sorted.length && less(sorted[i], fresh[j])) ? sorted[i++] : fresh[j++];
    const find = (x, y) => {
        let lo = 0, hi = n;
        while (lo < hi) {
            const mid = (lo + hi) >> 1, k = order[mid];
            if (X[k] < x || (X[k] === x && Y[k] < y)) lo = mid + 1;
            else hi = mid;
        }
        return lo < n && X[order[lo]] === x && Y[order[lo]] === y ? order[lo] : -1;
    };
    return {order, find};
}

/** Per map edge of a level (segs order), the triangle left and right of it (-1: none). */
function segmentSides(st) {
    const rep = st.rep ?? (st.rep = sortedEdges(st.triangles, st.halfedges, st.X.length).rep);
    const S = st.segs.length / 2, left = new Int32Array(S), right = new Int32Array(S), O = st.halfedges;
    for (let j = 0, s = 0; j < rep.length; j++) {
        if (!st.bits[j]) continue;
        const e = rep[j], t = (e / 3) | 0, u = O[e] < 0 ? -1 : (O[e] / 3) | 0;
        const forward = st.triangles[e] === st.segs[2 * s];
        left[s] = forward ? t : u;
        right[s++] = forward ? u : t;
    }
    return {left, right};
}

/**
 * Apply one refinement (section 10.3) to a level state; returns the finer level's.  The new
 * nodes go into the triangulation the state holds (`incremental`, the default) or every node
 * is triangulated again (the same triangles, in another order: a reference and a benchmark).
 */
export function refine(st, payload, nFeatures, maxNodes = MAX_NODES, incremental = true) {
    const rd = new Symbols(payload);
    const {X, Y, segs} = st;
    const n = X.length, S = segs.length / 2;
    // 1. Nodes coming back on the edges.
    const major = new Uint8Array(S), len = new Float64Array(S), ctx = new Array(S);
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
    const octx = new Array(2 * total);
    for (let s = 0, q = 0; s < S; s++) {
        const sp = Math.floor(len[s] / (count[s] + 1)), ca = C_ALONG + cls(sp), cc = C_ACROSS + cls(sp);
        for (let i = 0; i < count[s]; i++, q++) {
            octx[2 * q] = ca;
            octx[2 * q + 1] = cc;
        }
    }
    const off = rd.get(octx, 'inserted nodes');
    let NX = new Int32Array(n + total), NY = new Int32Array(n + total);
    NX.set(X);
    NY.set(Y);
    for (let s = 0, q = 0; s < S; s++) {
        const a = segs[2 * s], b = segs[2 * s + 1], c = count[s], L = len[s], c1 = c + 1;
        const m = major[s], Am = m === 0 ? X[a] : Y[a], An = m === 0 ? Y[a] : X[a];
        const Dm = m === 0 ? X[b] - X[a] : Y[b] - Y[a], Dn = m === 0 ? Y[b] - Y[a] : X[b] - X[a];
        const step = Math.sign(Dm);
        for (let i = 1; i <= c; i++, q++) {
            const t = off[2 * q] + floorDiv(i * L, c1);
            const pm = Am + step * t;
            require('REFN', pm >= 0 && pm < GRID_LIMIT, 'an inserted node is off the grid');
            // round(t Dn / L): exact in doubles while |t Dn| < 2^52, else in BigInt.
            const tn = 2 * t * Dn;
            const fl = Math.abs(tn) < 2 ** 52 ? floorDiv(tn + L, 2 * L)
                : Number(((r, d) => (r >= 0n ? r / d : -((-r + d - 1n) / d)))(
                    2n * BigInt(t) * BigInt(Dn) + BigInt(L), 2n * BigInt(L)));
            const pn = An + fl + off[2 * q + 1];
            require('REFN', pn >= 0 && pn < GRID_LIMIT, 'an inserted node is off the grid');
            NX[n + q] = m === 0 ? pm : pn;
            NY[n + q] = m === 0 ? pn : pm;
        }
    }
    let nodes = sortedNodes(NX, NY, n + total, st.order ?? (st.order = sortedNodes(X, Y, n).order));
    for (let i = 1; i < n + total; i++) {
        const u = nodes.order[i - 1], v = nodes.order[i];
        require('REFN', NX[u] !== NX[v] || NY[u] !== NY[v], 'an inserted node is already a node');
    }
    // 2. Chains coming back.
    const g = rd.get([C_CHAINS], 'chain count')[0];
    require('REFN', g >= 0, 'a negative chain count');
    require('REFN', rd.room(g), 'more chains than the payload can hold');
    const lens = rd.get(new Array(g).fill(C_LENGTH), 'chain lengths').map((v) => v + 2);
    let T = 0;
    for (const l of lens) {
        require('REFN', l >= 2, 'a chain of fewer than 2 points');
        T += l;
    }
    require('REFN', rd.room(2 * T), 'more chain points than the payload can hold');
    const first = new Uint8Array(T);
    for (let j = 0, p = 0; j < g; p += lens[j], j++) first[p] = 1;
    const PX = new Float64Array(T), PY = new Float64Array(T), one = [0];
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
        PX[j] = cx;
        PY[j] = cy;
    }
    // Chain points that are no node yet: new nodes, in order of first appearance.
    const cid = new Int32Array(T).fill(-1);
    const fresh = [];
    for (let j = 0; j < T; j++) {
        cid[j] = nodes.find(PX[j], PY[j]);
        if (cid[j] < 0) fresh.push(j);
    }
    if (fresh.length) {
        fresh.sort((i, j) => PX[i] - PX[j] || PY[i] - PY[j] || i - j);
        const firstOf = new Int32Array(fresh.length);
        let groups = 0;
        for (let i = 0; i < fresh.length; i++) {
            const j = fresh[i];
            if (i === 0 || PX[j] !== PX[fresh[i - 1]] || PY[j] !== PY[fresh[i - 1]]) firstOf[groups++] = j;
        }
        const starts = Array.from(firstOf.subarray(0, groups)).sort((i, j) => i - j);
        require('REFN', n + total + groups <= maxNodes,
            `${n + total + groups} nodes, beyond this decoder's limit of ${maxNodes} (max_nodes)`);
        const X3 = new Int32Array(n + total + groups), Y3 = new Int32Array(n + total + groups);
        X3.set(NX);
        Y3.set(NY);
        starts.forEach((j, r) => {
            X3[n + total + r] = PX[j];
            Y3[n + total + r] = PY[j];
        });
        NX = X3;
        NY = Y3;
        nodes = sortedNodes(NX, NY, NX.length, nodes.order);
        for (let j = 0; j < T; j++) if (cid[j] < 0) cid[j] = nodes.find(PX[j], PY[j]);
    }
    // 3. The finer level's edges: each edge of the level as its path, then the chains.
    const nOld = S + total;
    let nPairs = nOld;
    for (let j = 0; j < g; j++) nPairs += lens[j] - 1;
    const pf = new Int32Array(nPairs), pt = new Int32Array(nPairs), owner = new Int32Array(nOld);
    for (let s = 0, q = 0, k = 0; s < S; s++) {
        let prev = segs[2 * s];
        for (let i = 0; i < count[s]; i++, q++, k++) {
            pf[k] = prev;
            pt[k] = n + q;
            owner[k] = s;
            prev = n + q;
        }
        pf[k] = prev;
        pt[k] = segs[2 * s + 1];
        owner[k++] = s;
    }
    for (let j = 0, p = 0, k = nOld; j < g; p += lens[j], j++) {
        for (let i = p; i + 1 < p + lens[j]; i++, k++) {
            require('REFN', cid[i] !== cid[i + 1], 'a chain repeats a point');
            pf[k] = cid[i];
            pt[k] = cid[i + 1];
        }
    }
    const N = NX.length, {segs: newSegs, at} = sortPieces(pf, pt, N);
    const tr = incremental ? triangulate(NX, NY, newSegs, insertedMesh(st, NX, NY, count))
        : triangulate(NX, NY, newSegs);
    // 4. Faces, predicted from the sides of the coarser level's edges.
    const sides = segmentSides(st), sideL = new Int32Array(S), sideR = new Int32Array(S);
    for (let s = 0; s < S; s++) {
        const tl = sides.left[s], tr1 = sides.right[s];
        sideL[s] = tl < 0 ? -1 : st.triangleFace[tl];
        sideR[s] = tr1 < 0 ? -1 : st.triangleFace[tr1];
    }
    // Each region's prediction: the side of the old edge piece p -> q (or q -> p) bordering it
    // with the least key u N + v.
    const best = new Float64Array(tr.count).fill(Infinity), pred = new Int32Array(tr.count).fill(-1);
    const O2 = tr.halfedges;
    for (let j = 0, i = 0; j < tr.bits.length; j++) {
        if (!tr.bits[j]) continue;
        const k = at[i++];
        if (k >= nOld) continue;
        const e = tr.rep[j], twin = O2[e] < 0 ? -1 : (O2[e] / 3) | 0, fwd = tr.triangles[e] === pf[k];
        const p = pf[k], q = pt[k], s = owner[k];
        for (let side = 0; side < 2; side++) {
            const u = side ? q : p, v = side ? p : q, t = fwd === !side ? (e / 3) | 0 : twin;
            if (t < 0) continue;
            const r = tr.region[t], key = u * N + v;
            if (key < best[r]) {
                best[r] = key;
                pred[r] = side ? sideR[s] : sideL[s];
            }
        }
    }
    const has = new Array(tr.count);
    for (let r = 0; r < tr.count; r++) has[r] = C_FACE + (best[r] < Infinity ? 1 : 0);
    const sym = rd.get(has, 'faces');
    let seen = st.seen;
    const rfeat = new Int32Array(tr.count);
    for (let r = 0; r < tr.count; r++) {
        const s = sym[r];
        require('REFN', s >= 0, 'a negative face symbol');
        require('REFN', s !== 0 || best[r] < Infinity, 'a face without prediction keeps it');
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
    return {X: NX, Y: NY, segs: newSegs, triangles: tr.triangles, halfedges: tr.halfedges, edges: tr.edges,
        bits: tr.bits, rep: tr.rep, order: nodes.order, region: tr.region, faces: rfeat, triangleFace, seen};
}

// ---------------------------------------------------------------- the API

function toBytes(data) {
    return data instanceof ArrayBuffer ? new Uint8Array(data) : new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
}

/** Whether `data` is a progressive stream: minor version 3 or more, `LEVS` its sixth section
 * (the framing only; the decoder checks the rest). */
export function isProgressive(data) {
    const b = toBytes(data);
    if (!(b.length >= 12 && MAGIC.every((x, i) => b[i] === x) && b[8] + 256 * b[9] === 2 && b[10] + 256 * b[11] >= 3)) return false;
    let pos = 12;
    for (let k = 0; k < 5; k++) {
        if (pos + 8 > b.length) return false;
        pos += 12 + (b[pos + 4] | (b[pos + 5] << 8) | (b[pos + 6] << 16)) + b[pos + 7] * 2 ** 24;
    }
    return pos + 4 <= b.length && String.fromCharCode(...b.subarray(pos, pos + 4)) === 'LEVS';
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
        this.incremental = true; // false: every refinement triangulates all nodes again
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
        this.state = refine(this.state, payload, this.base.header.counts.features, this.maxNodes, this.incremental);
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
    const d = decodeBase(base, attr, features, limits, bytes[10] | (bytes[11] << 8));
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
