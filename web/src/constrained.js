// The canonical constrained Delaunay triangulation (docs/format.md section 3):
// the canonical Delaunay triangulation with the stream's constraint edges
// forced in, every other edge locally Delaunay under the perturbed test.
//
// The constraints go in one at a time, in a fixed pseudo-random order (nearly
// parallel constraints inserted in sorted order each cross the edges the one
// before made: quadratic; in random order the expected total is near linear).
// For a constraint a-b, walk from a to b through the triangles the open
// segment crosses: they form a cavity, on each side of a-b the polygon between
// a-b and the cavity's nodes there.  Each polygon is retriangulated as its own
// constrained Delaunay triangulation (Shewchuk and Brown's randomized cavity
// algorithm, expected time linear in the polygon) in the same triangle slots;
// nothing outside changes, and the result is again the constrained Delaunay
// triangulation.  When a node hangs into the cavity on a single edge (a
// polygon would repeat it) the crossed edges are flipped away instead (Sloan:
// flip any crossed edge whose quadrilateral is strictly convex), then Lawson
// flips, never flipping a constraint, restore local Delaunayness in the region.
// The result is unique, so neither the order nor the method changes it.

import {orient, inCirclePerturbed} from './predicates.js';
import {nextHe, prevHe} from './delaunay.js';
import {vertexHalfedges} from './regions.js';

/** A growable Int32Array stack. */
class IntList {
    constructor(n = 64) {
        this.a = new Int32Array(n);
        this.n = 0;
    }
    push(v) {
        if (this.n === this.a.length) {
            const grown = new Int32Array(2 * this.n);
            grown.set(this.a);
            this.a = grown;
        }
        this.a[this.n++] = v;
    }
}

/** A fixed pseudo-random permutation of 0..n-1 (Fisher-Yates on a 32-bit mulberry stream). */
function permutation(n) {
    const order = new Int32Array(n);
    for (let i = 0; i < n; i++) order[i] = i;
    let s = 0x9e3779b9;
    for (let k = n - 1; k > 0; k--) {
        s = (s + 0x6d2b79f5) | 0;
        let z = Math.imul(s ^ (s >>> 15), 1 | s);
        z = (z + Math.imul(z ^ (z >>> 7), 61 | z)) ^ z;
        const j = ((z ^ (z >>> 14)) >>> 0) % (k + 1);
        const t = order[k];
        order[k] = order[j];
        order[j] = t;
    }
    return order;
}

/**
 * Force the constraints into a canonical Delaunay triangulation, in place.
 *
 * @param {ArrayLike<number>} X  node x coordinates
 * @param {ArrayLike<number>} Y  node y coordinates
 * @param {Int32Array} tri  triangles (3 per triangle), modified
 * @param {Int32Array} opp  twin half-edges (-1 on the hull), modified
 * @param {Uint32Array|number[]} cons  constraint node pairs, flattened
 * @param {Int32Array} [vhe]  a half-edge leaving each node, the hull one on the hull
 *   (`vertexHalfedges`), kept so
 * @param {{crossed: number, tests: number, flips: number, legal: number, fallbacks: number}} [work]
 *   if given, counts of the work done (edges crossed, in-circle tests of the cavities, flips of
 *   crossed edges and Lawson flips in the fall-back, cavities left to it), for tests that bound it
 * @returns {Uint8Array} 1 on the half-edges of the constraints
 * @throws {Error} naming the constraint when it passes through a node or crosses another
 */
export function constrain(X, Y, tri, opp, cons, vhe = vertexHalfedges(tri, opp, X.length).vhe,
    work = {crossed: 0, tests: 0, flips: 0, legal: 0, fallbacks: 0}) {
    const m = tri.length;
    const isCons = new Uint8Array(m);
    const qpos = new Int32Array(m); // 1 + the position in `queue` of a crossed half-edge, or 0
    const inCavity = new Uint8Array(m / 3);
    const queue = new IntList(), slots = new IntList(), stack = new IntList();

    const o3 = (p, q, r) => orient(X[p], Y[p], X[q], Y[q], X[r], Y[r]);
    const link = (a, b) => {
        opp[a] = b;
        if (b >= 0) opp[b] = a;
    };
    const mark = (e) => {
        isCons[e] = 1;
        if (opp[e] >= 0) isCons[opp[e]] = 1;
    };
    const enqueue = (h) => {
        queue.push(h);
        qpos[h] = queue.n;
    };
    // Flip the edge of e0 (a -> b in (a, b, c)) with f0 (b -> a in (b, a, d)): the slots
    // then hold (d, b, c) and (c, a, d); d -> b moves to e0, c -> a to f0 (with their marks).
    const flip = (e0) => {
        const f0 = opp[e0], e2 = prevHe(e0), f2 = prevHe(f0);
        const a = tri[e0], b = tri[f0], c = tri[e2], d = tri[f2];
        const oe2 = opp[e2], of2 = opp[f2];
        const ce2 = isCons[e2], cf2 = isCons[f2], qe2 = qpos[e2], qf2 = qpos[f2];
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
        if (qf2) queue.a[qf2 - 1] = e0;
        if (qe2) queue.a[qe2 - 1] = f0;
        // a -> b and b -> a are gone; the hull half-edges c -> a and d -> b moved.
        if (vhe[a] === e0) vhe[a] = nextHe(f0);
        if (vhe[b] === f0) vhe[b] = nextHe(e0);
        if (vhe[c] === e2 && oe2 < 0) vhe[c] = f0;
        if (vhe[d] === f2 && of2 < 0) vhe[d] = e0;
    };
    const ahead = (a, b, p) => (X[p] - X[a]) * (X[b] - X[a]) + (Y[p] - Y[a]) * (Y[b] - Y[a]) > 0;
    const through = (k, v) => new Error(`constraint ${k} passes through node ${v}`);

    // The triangle of half-edge e leaving v, for the segment v -> t: 1 when v-t is already an
    // edge (now marked), 2 when the open segment leaves the triangle opposite v, else 0.
    const probe = (k, v, t, e) => {
        const u = tri[nextHe(e)], w = tri[prevHe(e)];
        if (u === t) { mark(e); return 1; }
        if (w === t) { mark(prevHe(e)); return 1; }
        const ou = o3(v, u, t), ow = o3(v, w, t);
        if (ou === 0 && ahead(v, t, u)) throw through(k, u);
        if (ow === 0 && ahead(v, t, w)) throw through(k, w);
        return ou > 0 && ow < 0 ? 2 : 0;
    };
    // The fans of both ends in lockstep (counter-clockwise from `vhe`, so none is missed on
    // the hull): the cost is that of the smaller fan, where many map edges meet at a hub.
    // Returns -1 when a-b is already an edge, else the half-edge leaving the end it starts from.
    const start = (k, a, b) => {
        let ea = vhe[a], eb = vhe[b];
        const sa = ea, sb = eb;
        while (ea >= 0 || eb >= 0) {
            if (ea >= 0) {
                const r = probe(k, a, b, ea);
                if (r === 1) return -1;
                if (r === 2) return ea;
                ea = opp[prevHe(ea)];
                if (ea === sa) ea = -1;
            }
            if (eb >= 0) {
                const r = probe(k, b, a, eb);
                if (r === 1) return -1;
                if (r === 2) return eb;
                eb = opp[prevHe(eb)];
                if (eb === sb) eb = -1;
            }
        }
        throw new Error(`constraint ${k}: no triangle at node ${a} leads to node ${b}`);
    };

    const order = permutation(cons.length / 2);
    for (let i = 0; i < order.length; i++) {
        const k = order[i];
        let a = cons[2 * k], b = cons[2 * k + 1];
        const e = start(k, a, b);
        if (e < 0) continue;
        if (tri[e] !== a) [a, b] = [b, a];
        // The crossed half-edges, each from the right of a -> b to its left, and the slots of
        // the crossed triangles, in order from a to b.
        queue.n = 0;
        slots.n = 0;
        slots.push((e / 3) | 0);
        let h = nextHe(e);
        for (;;) {
            if (isCons[h]) throw new Error(`constraint ${k} crosses another constraint`);
            enqueue(h);
            work.crossed++;
            const o = opp[h];
            if (o < 0) throw new Error(`constraint ${k} leaves the convex hull`);
            slots.push((o / 3) | 0);
            const v = tri[prevHe(o)];
            if (v === b) break;
            const s = o3(a, b, v);
            if (s === 0) throw through(k, v);
            h = s > 0 ? nextHe(o) : prevHe(o);
        }
        if (retriangulate(a, b)) {
            for (let j = 0; j < queue.n; j++) qpos[queue.a[j]] = 0;
            if (!markIn(a, b)) throw new Error(`constraint ${k} could not be inserted`);
        } else {
            work.fallbacks++;
            sloan(k, a, b);
        }
    }
    return isCons;

    // Marks the half-edge a -> b among the cavity's slots; false if it is not there.
    function markIn(a, b) {
        for (let j = 0; j < slots.n; j++) {
            for (let g = 3 * slots.a[j]; g < 3 * slots.a[j] + 3; g++) {
                if (tri[g] === a && tri[nextHe(g)] === b) {
                    mark(g);
                    return true;
                }
            }
        }
        return false;
    }

    // The cavity of the crossed triangles retriangulated directly: on each side of a -> b
    // the constrained Delaunay triangulation of the polygon between the segment and the
    // cavity's nodes there, written into the same slots and linked to the triangles around.
    // Returns false, changing nothing, when a node hangs into the cavity.
    function retriangulate(a, b) {
        const upper = [a], lower = [a];
        for (let j = 0; j < queue.n; j++) {
            const q = queue.a[j], r = tri[q], l = tri[nextHe(q)];
            if (lower[lower.length - 1] !== r) lower.push(r);
            if (upper[upper.length - 1] !== l) upper.push(l);
        }
        upper.push(b);
        lower.push(b);
        if (upper.length + lower.length - 4 !== slots.n) return false;
        // Local numbers of the cavity's nodes: a repeated node is one hanging into it.
        const local = new Map();
        for (const v of upper) if (!local.has(v)) local.set(v, local.size);
        for (const v of lower) if (!local.has(v)) local.set(v, local.size);
        if (local.size !== upper.length + lower.length - 2) return false;
        const L = local.size, dir = (x, y) => local.get(x) * L + local.get(y);
        // The cavity's outer edges, by direction: the twin outside and its mark.
        for (let j = 0; j < slots.n; j++) inCavity[slots.a[j]] = 1;
        const outer = new Map();
        let inner = false;
        for (let j = 0; j < slots.n && !inner; j++) {
            for (let g = 3 * slots.a[j]; g < 3 * slots.a[j] + 3; g++) {
                const o = opp[g];
                if (qpos[g] || (o >= 0 && qpos[o])) continue; // crossed
                if (o >= 0 && inCavity[(o / 3) | 0]) { inner = true; break; }
                outer.set(dir(tri[g], tri[nextHe(g)]), [o, isCons[g]]);
            }
        }
        for (let j = 0; j < slots.n; j++) inCavity[slots.a[j]] = 0;
        if (inner) return false;
        const tris = [];
        polygonCdt(upper, tris);
        polygonCdt(lower.reverse(), tris);
        if (tris.length !== 3 * slots.n) throw new Error('cavity triangle count');
        // Nodes whose half-edge leaving them is rewritten get one of the new ones (the hull
        // one on the hull).
        for (let j = 0; j < slots.n; j++) {
            for (let g = 3 * slots.a[j]; g < 3 * slots.a[j] + 3; g++) {
                if (vhe[tri[g]] === g) vhe[tri[g]] = -1;
            }
        }
        const twin = new Map();
        for (let j = 0; j < slots.n; j++) {
            const t = slots.a[j];
            for (let c = 0; c < 3; c++) {
                const g = 3 * t + c;
                tri[g] = tris[3 * j + c];
                qpos[g] = 0;
            }
            for (let c = 0; c < 3; c++) {
                const g = 3 * t + c, x = tri[g], y = tri[nextHe(g)], key = dir(x, y);
                const out = outer.get(key);
                if (out !== undefined) {
                    link(g, out[0]);
                    isCons[g] = out[1];
                } else {
                    isCons[g] = 0;
                    const back = twin.get(dir(y, x));
                    if (back === undefined) twin.set(key, g);
                    else link(g, back);
                }
            }
        }
        for (let j = 0; j < slots.n; j++) {
            for (let g = 3 * slots.a[j]; g < 3 * slots.a[j] + 3; g++) {
                if (opp[g] < 0 || vhe[tri[g]] < 0) vhe[tri[g]] = g;
            }
        }
        return true;
    }

    // The constrained Delaunay triangulation of the polygon V[0] -> V[last] (the base) back
    // along V, V lying left of the base, appended to `out` (counter-clockwise triples):
    // Shewchuk and Brown's cavity algorithm.  The chain nodes leave a linked list in a random
    // order and come back in the opposite one, each digging out the triangles whose circle
    // holds it (or that it would overlap) from the list edge it returns to.
    function polygonCdt(V, out) {
        const n = V.length;
        if (n < 3) return;
        const nxt = new Int32Array(n), prv = new Int32Array(n);
        for (let i = 0; i < n; i++) {
            nxt[i] = i + 1;
            prv[i] = i - 1;
        }
        const perm = permutation(n - 2);
        for (let i = 0; i < n - 2; i++) perm[i] += 1;
        for (let j = n - 3; j > 0; j--) {
            const u = perm[j];
            nxt[prv[u]] = nxt[u];
            prv[nxt[u]] = prv[u];
        }
        const apex = new Map(); // per directed edge x -> y of a triangle (x, y, c): c
        const add = (x, y, c) => {
            apex.set(x * n + y, c);
            apex.set(y * n + c, x);
            apex.set(c * n + x, y);
        };
        const P = (i) => V[i];
        add(0, n - 1, perm[0]);
        const dig = new IntList();
        for (let j = 1; j < n - 2; j++) {
            const u = perm[j], pu = P(u);
            dig.n = 0;
            dig.push(prv[u]);
            dig.push(nxt[u]);
            while (dig.n > 0) {
                const y = dig.a[--dig.n], x = dig.a[--dig.n];
                const z = apex.get(y * n + x); // the triangle (y, x, z) across x -> y
                if (z !== undefined) {
                    work.tests++;
                    const px = P(x), py = P(y), pz = P(z);
                    if (o3(px, py, pu) <= 0 ||
                        inCirclePerturbed(X[py], Y[py], X[px], Y[px], X[pz], Y[pz], X[pu], Y[pu])) {
                        apex.delete(y * n + x);
                        apex.delete(x * n + z);
                        apex.delete(z * n + y);
                        dig.push(z);
                        dig.push(y);
                        dig.push(x);
                        dig.push(z);
                        continue;
                    }
                }
                add(x, y, u);
            }
        }
        // Collected by a walk from the base.
        const span = [0, n - 1];
        while (span.length) {
            const y = span.pop(), x = span.pop();
            const c = apex.get(x * n + y);
            if (c === undefined) continue;
            out.push(V[x], V[y], V[c]);
            span.push(c, y, x, c);
        }
    }

    // Sloan's insertion: flip a crossed edge whenever its quadrilateral is strictly convex;
    // the new diagonal goes back into the queue while it still crosses a -> b.  Valid for any
    // cavity, a node hanging into it included.  Then Lawson from every edge of the region.
    function sloan(k, a, b) {
        for (let head = 0; head < queue.n; head++) {
            const x = queue.a[head];
            qpos[x] = 0;
            const f = opp[x];
            const c = tri[prevHe(x)], d = tri[prevHe(f)];
            if (o3(c, d, tri[x]) * o3(c, d, tri[f]) < 0) {
                work.flips++;
                flip(x); // the new diagonal c -> d sits at prevHe(x)
                if (o3(a, b, c) * o3(a, b, d) < 0) enqueue(prevHe(x));
            } else {
                enqueue(x);
            }
            if (head > 100000 + 50 * queue.n) throw new Error(`constraint ${k}: no progress`);
        }
        for (let j = 0; j < queue.n; j++) qpos[queue.a[j]] = 0;
        queue.n = 0;
        if (!markIn(a, b)) throw new Error(`constraint ${k} could not be inserted`);
        stack.n = 0;
        for (let j = 0; j < slots.n; j++) {
            for (let g = 3 * slots.a[j]; g < 3 * slots.a[j] + 3; g++) stack.push(g);
        }
        while (stack.n > 0) {
            const e = stack.a[--stack.n];
            const o = opp[e];
            if (o < 0 || isCons[e]) continue;
            const p = tri[e], q = tri[nextHe(e)], r = tri[prevHe(e)], s = tri[prevHe(o)];
            if (!inCirclePerturbed(X[p], Y[p], X[q], Y[q], X[r], Y[r], X[s], Y[s])) continue;
            work.legal++;
            flip(e);
            stack.push(e);
            stack.push(nextHe(e));
            stack.push(o);
            stack.push(nextHe(o));
        }
    }
}
