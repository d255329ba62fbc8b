// The canonical constrained Delaunay triangulation (docs/format.md section 3):
// the canonical Delaunay triangulation with the stream's constraint edges
// forced in, every other edge locally Delaunay under the perturbed test.
//
// Each constraint a-b is inserted by Sloan's flips: walk from a to b collecting
// the edges the open segment crosses, then flip any crossed edge whose
// quadrilateral is strictly convex until none crosses (valid for any
// triangulation, no polygon retriangulation).  A final Lawson pass, never
// flipping a constraint, reaches the unique constrained Delaunay
// triangulation, whatever the insertion order.  It starts from the edges of the
// triangles the insertions changed: an edge between two unchanged triangles is
// still locally Delaunay, as it was in the Delaunay triangulation.

import {orient, inCirclePerturbed} from './predicates.js';
import {nextHe, prevHe} from './delaunay.js';
import {vertexHalfedges} from './regions.js';

/**
 * Force the constraints into a canonical Delaunay triangulation, in place.
 *
 * @param {ArrayLike<number>} X  node x coordinates
 * @param {ArrayLike<number>} Y  node y coordinates
 * @param {Int32Array} tri  triangles (3 per triangle), modified
 * @param {Int32Array} opp  twin half-edges (-1 on the hull), modified
 * @param {Uint32Array|number[]} cons  constraint node pairs, flattened
 * @param {Int32Array} [vhe]  a half-edge leaving each node, the hull one on the hull
 *   (`vertexHalfedges`), kept so by the flips
 * @returns {Uint8Array} 1 on the half-edges of the constraints
 * @throws {Error} naming the constraint when it passes through a node or crosses another
 */
export function constrain(X, Y, tri, opp, cons, vhe = vertexHalfedges(tri, opp, X.length).vhe) {
    const m = tri.length;
    const isCons = new Uint8Array(m);
    const qpos = new Int32Array(m); // 1 + the position in the queue of a crossed half-edge, or 0
    const changed = new Uint8Array(m / 3), changedList = new Int32Array(m / 3);
    let nChanged = 0;
    const touch = (e) => {
        const t = (e / 3) | 0;
        if (!changed[t]) {
            changed[t] = 1;
            changedList[nChanged++] = t;
        }
    };
    // The crossed half-edges of one constraint (a queue, reused by every constraint).
    let queue = new Int32Array(64), qlen = 0;
    const enqueue = (h) => {
        if (qlen === queue.length) {
            const grown = new Int32Array(2 * qlen);
            grown.set(queue);
            queue = grown;
        }
        queue[qlen++] = h;
        qpos[h] = qlen;
    };

    const o3 = (p, q, r) => orient(X[p], Y[p], X[q], Y[q], X[r], Y[r]);
    const link = (a, b) => {
        opp[a] = b;
        if (b >= 0) opp[b] = a;
    };
    const mark = (e) => {
        isCons[e] = 1;
        if (opp[e] >= 0) isCons[opp[e]] = 1;
    };
    // Flip the edge of e0 (a -> b in (a, b, c)) with f0 (b -> a in (b, a, d)): the slots
    // then hold (d, b, c) and (c, a, d); d -> b moves to e0, c -> a to f0 (with their marks).
    const flip = (e0) => {
        const f0 = opp[e0], e2 = prevHe(e0), f2 = prevHe(f0);
        const a = tri[e0], b = tri[f0], c = tri[e2], d = tri[f2];
        const oe2 = opp[e2], of2 = opp[f2];
        const ce2 = isCons[e2], cf2 = isCons[f2], qe2 = qpos[e2], qf2 = qpos[f2];
        touch(e0);
        touch(f0);
        tri[e0] = d;
        tri[f0] = c;
        link(e0, of2);
        link(f0, oe2);
        link(e2, f2);
        isCons[e0] = cf2;
        isCons[f0] = ce2;
        isCons[e2] = isCons[f2] = 0;
        qpos[e2] = qpos[f2] = 0;
        qpos[e0] = qf2;
        qpos[f0] = qe2;
        if (qf2) queue[qf2 - 1] = e0;
        if (qe2) queue[qe2 - 1] = f0;
        // a -> b and b -> a are gone; the hull half-edges c -> a and d -> b moved.
        if (vhe[a] === e0) vhe[a] = nextHe(f0);
        if (vhe[b] === f0) vhe[b] = nextHe(e0);
        if (vhe[c] === e2 && oe2 < 0) vhe[c] = f0;
        if (vhe[d] === f2 && of2 < 0) vhe[d] = e0;
    };
    // The half-edges leaving v, one per triangle around it, counter-clockwise (from the hull
    // half-edge on the hull, so none is missed).
    const out = []; // reused by every fan
    const fan = (v) => {
        const start = vhe[v];
        out.length = 0;
        let e = start;
        do {
            out.push(e);
            e = opp[prevHe(e)];
        } while (e >= 0 && e !== start);
        return out;
    };
    const ahead = (a, b, p) => (X[p] - X[a]) * (X[b] - X[a]) + (Y[p] - Y[a]) * (Y[b] - Y[a]) > 0;
    const through = (k, v) => new Error(`constraint ${k} passes through node ${v}`);

    for (let k = 0; k < cons.length / 2; k++) {
        const a = cons[2 * k], b = cons[2 * k + 1];
        let h = -1, done = false;
        for (const e of fan(a)) { // the triangle at a that the segment a -> b leaves through
            const u = tri[nextHe(e)], w = tri[prevHe(e)];
            if (u === b) { mark(e); done = true; break; }
            if (w === b) { mark(prevHe(e)); done = true; break; }
            const ou = o3(a, u, b), ow = o3(a, w, b);
            if (ou === 0 && ahead(a, b, u)) throw through(k, u);
            if (ow === 0 && ahead(a, b, w)) throw through(k, w);
            if (ou > 0 && ow < 0) { h = nextHe(e); break; }
        }
        if (done) continue;
        if (h < 0) throw new Error(`constraint ${k}: no triangle at node ${a} leads to node ${b}`);
        qlen = 0;
        for (;;) { // crossed edges, each oriented from the right of a -> b to its left
            if (isCons[h]) throw new Error(`constraint ${k} crosses another constraint`);
            enqueue(h);
            const o = opp[h];
            if (o < 0) throw new Error(`constraint ${k} leaves the convex hull`);
            const v = tri[prevHe(o)];
            if (v === b) break;
            const s = o3(a, b, v);
            if (s === 0) throw through(k, v);
            h = s > 0 ? nextHe(o) : prevHe(o);
        }
        for (let head = 0; head < qlen; head++) { // Sloan: flip convex crossings
            const x = queue[head];
            qpos[x] = 0;
            const f = opp[x];
            const c = tri[prevHe(x)], d = tri[prevHe(f)];
            if (o3(c, d, tri[x]) * o3(c, d, tri[f]) < 0) {
                flip(x); // the new diagonal c -> d sits at prevHe(x)
                if (o3(a, b, c) * o3(a, b, d) < 0) {
                    enqueue(prevHe(x));
                }
            } else {
                enqueue(x);
            }
            if (head > 100000 + 50 * qlen) throw new Error(`constraint ${k}: no progress`);
        }
        let found = false;
        for (const e of fan(a)) {
            if (tri[nextHe(e)] === b) { mark(e); found = true; break; }
        }
        if (!found) throw new Error(`constraint ${k} could not be inserted`);
    }
    // Lawson, never flipping a constraint, from the edges of the changed triangles (its own
    // flips push their neighbours).
    let stack = new Int32Array(3 * nChanged + 64), sp = 0;
    for (let i = 0; i < nChanged; i++) {
        const t = changedList[i];
        for (let e = 3 * t; e < 3 * t + 3; e++) {
            const o = opp[e]; // an edge between two changed triangles once, from its lower side
            if (o >= 0 && !isCons[e] && (o > e || !changed[(o / 3) | 0])) stack[sp++] = e;
        }
    }
    while (sp > 0) {
        const e = stack[--sp];
        const o = opp[e];
        if (o < 0 || isCons[e]) continue;
        const a = tri[e], b = tri[nextHe(e)], c = tri[prevHe(e)], d = tri[prevHe(o)];
        if (!inCirclePerturbed(X[a], Y[a], X[b], Y[b], X[c], Y[c], X[d], Y[d])) continue;
        flip(e);
        if (sp + 4 > stack.length) {
            const grown = new Int32Array(2 * stack.length);
            grown.set(stack);
            stack = grown;
        }
        stack[sp++] = e;
        stack[sp++] = nextHe(e);
        stack[sp++] = o;
        stack[sp++] = nextHe(o);
    }
    return isCons;
}
