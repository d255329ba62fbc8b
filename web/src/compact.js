// The compact profile's sections (docs/format.md sections 4 and 5.1-5.3): four
// independent range-coded payloads with context models.

import {StreamError, require} from './errors.js';
import {vertexHalfedges} from './regions.js';
import {RangeDecoder, models, PREFIX_SLOTS, SUFFIX_SLOTS, UINT_SLOTS, SIGN_SLOTS} from './rangecoder.js';

const MAG_CLASSES = 16;

function magClass(v) {
    const a = Math.abs(v);
    if (a === 0) return 0;
    const bits = a >= 2 ** 31 ? 32 : 32 - Math.clz32(a); // |v| < 2^34; classes cap at 15 anyway
    return bits < 15 ? bits : 15;
}

const sign3 = (v) => (v > 0 ? 2 : v < 0 ? 0 : 1);

/** round(p / q) = floor((2p + q) / (2q)) for q > 0, exactly (p may need 62 bits). */
function roundDiv(p, q) {
    const num = 2n * p + q, den = 2n * q;
    return num >= 0n ? num / den : -((-num + den - 1n) / den);
}

/** The models of one kind of delta (section 5.1): sign models by size class and sign, prefix
 * models (Elias-gamma) or class trees (classes) by halved size class; `S` is the section's
 * shared suffix table (gamma) or its table of top bits (classes). */
function deltaModels() {
    return {ZX: models(3 * MAG_CLASSES * SIGN_SLOTS), ZY: models(3 * MAG_CLASSES * SIGN_SLOTS),
        PX: models(8 * PREFIX_SLOTS), PY: models(8 * PREFIX_SLOTS),
        TX: models(8 * TREE_SLOTS), TY: models(8 * TREE_SLOTS)};
}

const TREE_SLOTS = 32; // a class tree: nodes 1 … 31

/** A signed integer of NODE: Elias-gamma with the sign model at `z` and the prefix model at
 * `p`, or by size class with the sign bit at `z + 1` and the tree at `t`. */
function sint(rc, classes, Z, z, P, p, T, t, S) {
    return classes ? rc.classSint(Z, z + 1, T, t, S) : rc.sintWith(Z, z, P, p, S, 0);
}

/** Decode a delta into `out.dx`, `out.dy` (an object reused across nodes: no allocation). */
function decodeDelta(rc, classes, m, S, px, py, out) {
    const cx = magClass(px), dx = sint(rc, classes, m.ZX, (3 * cx + sign3(px)) * SIGN_SLOTS,
        m.PX, (cx >> 1) * PREFIX_SLOTS, m.TX, (cx >> 1) * TREE_SLOTS, S);
    const cy = magClass(dx), dy = sint(rc, classes, m.ZY, (3 * cy + sign3(py)) * SIGN_SLOTS,
        m.PY, (cy >> 1) * PREFIX_SLOTS, m.TY, (cy >> 1) * TREE_SLOTS, S);
    out.dx = dx;
    out.dy = dy;
}

/** Section 5.1: original vertices as deltas from the last original; Steiner points on the
 * segment of the last two originals or as deltas from the previous node.  From version 2.4
 * (`minor >= 4`) a mode decision first: integers by size class (0) or Elias-gamma (1). */
export function decodeNodesCompact(payload, n, minor = 4) {
    const rc = new RangeDecoder(payload, 'NODE');
    const classes = minor >= 4 && rc.bit(models(1), 0) === 0;
    const S = models(classes ? 32 : SUFFIX_SLOTS), FX = models(PREFIX_SLOTS), FY = models(PREFIX_SLOTS);
    const ST = models(3 * MAG_CLASSES), ON = models(3);
    const orig = deltaModels(), off = deltaModels();
    const ZA = models(MAG_CLASSES * SIGN_SLOTS), PA = models(MAG_CLASSES * PREFIX_SLOTS);
    const TA = models(MAG_CLASSES * TREE_SLOTS);
    const ZC = models(SIGN_SLOTS), PC = models(PREFIX_SLOTS), TC = models(TREE_SLOTS);
    const X = new Float64Array(n), Y = new Float64Array(n), steiner = new Uint8Array(n);
    let qx = 0, qy = 0, ax = 0, ay = 0, bx = 0, by = 0, originals = 0;
    let pdx = 0, pdy = 0, sdx = 0, sdy = 0, tprev = 0, since = 0;
    const delta = {dx: 0, dy: 0};
    for (let k = 0; k < n; k++) {
        const st = rc.bit(ST, (since < 2 ? since : 2) * MAG_CLASSES + Math.max(magClass(pdx), magClass(pdy)));
        let x, y;
        if (k === 0) {
            if (classes) { // 30 direct bits per coordinate, in two groups of 15
                x = rc.directBits(15) * 32768 + rc.directBits(15);
                y = rc.directBits(15) * 32768 + rc.directBits(15);
            } else {
                x = rc.uintWith(FX, 0, S, 0);
                y = rc.uintWith(FY, 0, S, 0);
            }
            bx = x;
            by = y;
        } else if (!st) {
            decodeDelta(rc, classes, orig, S, pdx, pdy, delta);
            const dx = delta.dx, dy = delta.dy;
            x = bx + dx;
            y = by + dy;
            pdx = dx;
            pdy = dy;
        } else {
            const on = originals >= 2 ? rc.bit(ON, since < 2 ? since : 2) : 0;
            if (on) {
                const Dx = bx - ax, Dy = by - ay;
                const major = Math.abs(Dx) >= Math.abs(Dy) ? 0 : 1;
                const dm = major === 0 ? Dx : Dy, dn = major === 0 ? Dy : Dx;
                const len = Math.abs(dm), step = dm >= 0 ? 1 : -1;
                if (len === 0) throw new StreamError('NODE', `nodes: node ${k} refers to an empty segment`);
                const c = magClass(len);
                const t = sint(rc, classes, ZA, c * SIGN_SLOTS, PA, c * PREFIX_SLOTS, TA, c * TREE_SLOTS, S) +
                    Math.floor((tprev + len) / 2);
                const across = sint(rc, classes, ZC, 0, PC, 0, TC, 0, S);
                if (!(t >= 0 && t <= len)) throw new StreamError('NODE', `nodes: node ${k} lies off its segment`);
                const am = major === 0 ? ax : ay, an = major === 0 ? ay : ax;
                const pm = am + step * t;
                const pn = an + Number(roundDiv(BigInt(t) * BigInt(dn), BigInt(len))) + across;
                x = major === 0 ? pm : pn;
                y = major === 0 ? pn : pm;
                tprev = t;
            } else {
                decodeDelta(rc, classes, off, S, sdx, sdy, delta);
                const dx = delta.dx, dy = delta.dy;
                x = qx + dx;
                y = qy + dy;
                sdx = dx;
                sdy = dy;
            }
        }
        if (!(x >= 0 && y >= 0 && x < 2 ** 30 && y < 2 ** 30)) { // no message built per node
            throw new StreamError('NODE', `nodes: node ${k} (${x}, ${y}) lies outside the grid`);
        }
        X[k] = x;
        Y[k] = y;
        steiner[k] = st;
        qx = x;
        qy = y;
        if (st) {
            since++;
        } else {
            ax = bx;
            ay = by;
            bx = x;
            by = y;
            originals++;
            since = 0;
            tprev = 0;
        }
    }
    rc.finish('nodes');
    return {X, Y, steiner};
}

/** Section 5.2: one bit per sorted edge, in the context of the degrees so far; `known[e]` is 1
 * for a constraint edge, whose bit (1) is not sent. */
export function decodeEdgeBitsCompact(payload, edges, steiner, n, known) {
    const rc = new RangeDecoder(payload, 'EDGE');
    const EB = models(192);
    const E = edges.length / 2, deg = new Uint8Array(n), bits = new Uint8Array(E);
    // jump[v]: (v - 1, v) or (v, v + 1) is no edge (or does not exist).
    const joins = new Uint8Array(n + 1), jump = new Uint8Array(n);
    for (let e = 0; e < E; e++) if (edges[2 * e + 1] === edges[2 * e] + 1) joins[edges[2 * e + 1]] = 1;
    for (let v = 0; v < n; v++) jump[v] = !joins[v] || v + 1 === n || !joins[v + 1] ? 1 : 0;
    for (let e = 0; e < E; e++) {
        const a = edges[2 * e], b = edges[2 * e + 1];
        const da = deg[a] < 3 ? deg[a] : 3, db = deg[b] < 2 ? deg[b] : 2;
        const ctx = (((((a + 1 === b ? 1 : 0) * 4 + da) * 3 + db) * 2 + steiner[a]) * 2 + steiner[b]) * 2 + jump[b];
        const bit = known[e] ? 1 : rc.bit(EB, ctx);
        bits[e] = bit;
        if (bit) {
            if (deg[a] < 255) deg[a]++;
            if (deg[b] < 255) deg[b]++;
        }
    }
    rc.finish('edge bits');
    return bits;
}

/** Section 4 (compact): the `count` constraints, read against the unconstrained Delaunay
 * triangulation (`tri`, `opp`: triangles and twin half-edges; `vhe`: a half-edge leaving each
 * node, the hull one on the hull); flat pairs, the consecutive ones first. */
export function decodeConstraintsCompact(payload, count, tri, opp, n, vhe = vertexHalfedges(tri, opp, n).vhe) {
    const rc = new RangeDecoder(payload, 'CONS');
    const CB = models(2), CA = models(UINT_SLOTS), CS = models(UINT_SLOTS);
    const out = new Uint32Array(2 * count);
    const m = tri.length;
    const joins = new Uint8Array(n); // joins[i]: (i, i + 1) is an edge
    for (let e = 0; e < m; e++) {
        const a = tri[e], b = tri[e % 3 === 2 ? e - 2 : e + 1];
        if (b === a + 1) joins[a] = 1;
        else if (a === b + 1) joins[b] = 1; // a hull edge has one half-edge
    }
    const isEdge = (a, b) => { // the fan of a, counter-clockwise from its hull half-edge
        let e = vhe[a];
        const start = e;
        if (e < 0) return false; // no triangle at all
        for (;;) {
            if (tri[e % 3 === 2 ? e - 2 : e + 1] === b) return true;
            const p = e % 3 === 0 ? e + 2 : e - 1;
            if (tri[p] === b) return true;
            e = opp[p];
            if (e < 0 || e === start) return false;
        }
    };
    let c = 0, prev = 0;
    for (let i = 0; i + 1 < n; i++) {
        if (joins[i]) continue;
        prev = rc.bit(CB, prev);
        if (prev) {
            if (c >= count) throw new StreamError('CONS', `constraints: more than the header's ${count}`);
            out[2 * c] = i;
            out[2 * c + 1] = i + 1;
            c++;
        }
    }
    let last = 0, lastTo = -1;
    for (; c < count; c++) {
        const a = last + rc.uint(CA, 0), b = a + 2 + rc.uint(CS, 0);
        if (b >= n) throw new StreamError('CONS', `constraints: (${a}, ${b}) refers to a node that does not exist`);
        require('CONS', a !== last || b > lastTo, 'constraints: not sorted and distinct');
        if (isEdge(a, b)) throw new StreamError('CONS', `constraints: (${a}, ${b}) is a Delaunay edge`);
        out[2 * c] = a;
        out[2 * c + 1] = b;
        last = a;
        lastTo = b;
    }
    rc.finish('constraints');
    return out;
}

/** Section 5.3: the feature of every region, -1 for none. */
export function decodeFacesCompact(payload, nRegions) {
    const rc = new RangeDecoder(payload, 'FACE');
    const NEW = models(3), NONE = models(3), IDX = models(UINT_SLOTS);
    const out = new Int32Array(nRegions);
    let seen = 0, prev = 0;
    const recent = new RecentUse(nRegions); // features by last use
    for (let r = 0; r < nRegions; r++) {
        let kind = 0;
        if (!rc.bit(NEW, prev)) kind = rc.bit(NONE, prev) ? 1 : 2;
        let f = kind === 0 ? seen++ : -1;
        if (kind === 2) {
            const rank = rc.uint(IDX, 0);
            if (rank >= recent.size) {
                throw new StreamError('FACE', `regions: region ${r} refers to feature rank ${rank}, ` +
                    `only ${recent.size} features have appeared`);
            }
            f = recent.takeRank(rank);
        }
        if (kind !== 1) recent.push(f);
        out[r] = f;
        prev = kind;
    }
    rc.finish('regions');
    return out;
}

/**
 * Features by last use, for the move-to-front ranks of section 5.3: a Fenwick tree over use
 * times finds the feature of a rank in O(log n) (a list took O(rank): quadratic on big maps).
 */
export class RecentUse {
    constructor(uses) {
        this.tree = new Int32Array(uses + 1);
        this.featureAt = new Int32Array(uses + 1);
        this.now = 0;
        this.size = 0;
        this.top = 1;
        while (this.top * 2 <= uses) this.top *= 2;
    }

    /** Feature f used now (it is not in the list). */
    push(f) {
        const s = ++this.now;
        this.featureAt[s] = f;
        this.add(s, 1);
        this.size++;
    }

    /** The feature used `rank` features before the last (rank < size), taken out. */
    takeRank(rank) {
        const tree = this.tree;
        let k = this.size - rank, s = 0; // the k-th slot still present, in time order
        for (let step = this.top; step; step >>= 1) {
            if (s + step < tree.length && tree[s + step] < k) {
                s += step;
                k -= tree[s];
            }
        }
        s++;
        this.add(s, -1);
        this.size--;
        return this.featureAt[s];
    }

    add(s, d) {
        const tree = this.tree;
        for (; s < tree.length; s += s & -s) tree[s] += d;
    }
}
