// The compact profile's sections (docs/format.md sections 5.1-5.3): three
// independent range-coded payloads with context models.

import {require} from './errors.js';
import {RangeDecoder, models, UINT_SLOTS, SINT_SLOTS} from './rangecoder.js';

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

/** Section 5.1: original vertices as deltas from the last original; Steiner points on the
 * segment of the last two originals or as deltas from the previous node. */
export function decodeNodesCompact(payload, n) {
    const rc = new RangeDecoder(payload, 'NODE');
    const FX = models(UINT_SLOTS), FY = models(UINT_SLOTS), ST = models(3 * MAG_CLASSES), ON = models(3);
    const DX = models(3 * MAG_CLASSES * SINT_SLOTS), DY = models(3 * MAG_CLASSES * SINT_SLOTS);
    const SX = models(3 * MAG_CLASSES * SINT_SLOTS), SY = models(3 * MAG_CLASSES * SINT_SLOTS);
    const AL = models(MAG_CLASSES * SINT_SLOTS), AC = models(SINT_SLOTS);
    const X = new Float64Array(n), Y = new Float64Array(n), steiner = new Uint8Array(n);
    let qx = 0, qy = 0, ax = 0, ay = 0, bx = 0, by = 0, originals = 0;
    let pdx = 0, pdy = 0, sdx = 0, sdy = 0, tprev = 0, since = 0;
    for (let k = 0; k < n; k++) {
        const st = rc.bit(ST, (since < 2 ? since : 2) * MAG_CLASSES + Math.max(magClass(pdx), magClass(pdy)));
        let x, y;
        if (k === 0) {
            x = rc.uint(FX, 0);
            y = rc.uint(FY, 0);
            bx = x;
            by = y;
        } else if (!st) {
            const dx = rc.sint(DX, (3 * magClass(pdx) + sign3(pdx)) * SINT_SLOTS);
            const dy = rc.sint(DY, (3 * magClass(dx) + sign3(pdy)) * SINT_SLOTS);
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
                require('NODE', len > 0, `nodes: node ${k} refers to an empty segment`);
                const t = rc.sint(AL, magClass(len) * SINT_SLOTS) + Math.floor((tprev + len) / 2);
                require('NODE', t >= 0 && t <= len, `nodes: node ${k} lies off its segment`);
                const across = rc.sint(AC, 0);
                const am = major === 0 ? ax : ay, an = major === 0 ? ay : ax;
                const pm = am + step * t;
                const pn = an + Number(roundDiv(BigInt(t) * BigInt(dn), BigInt(len))) + across;
                x = major === 0 ? pm : pn;
                y = major === 0 ? pn : pm;
                tprev = t;
            } else {
                const dx = rc.sint(SX, (3 * magClass(sdx) + sign3(sdx)) * SINT_SLOTS);
                const dy = rc.sint(SY, (3 * magClass(dx) + sign3(sdy)) * SINT_SLOTS);
                x = qx + dx;
                y = qy + dy;
                sdx = dx;
                sdy = dy;
            }
        }
        require('NODE', x >= 0 && y >= 0 && x < 2 ** 30 && y < 2 ** 30,
            `nodes: node ${k} (${x}, ${y}) lies outside the grid`);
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

/** Section 5.2: one bit per sorted edge, in the context of the degrees so far. */
export function decodeEdgeBitsCompact(payload, edges, steiner, n) {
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
export function decodeFacesCompact(payload, nRegions) {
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

