// The canonical Delaunay triangulation (docs/format.md section 3) by a radial
// sweep with exact predicates, the algorithm of the reference core
// (src/pmcdt/_core/delaunay.cpp; Sloan's sweep-hull in delaunator's layout).
//
// The points are visited in order of their exact squared distance from an
// integer centre c.  Every visited point lies in the closed disc around c
// through the last one, and a disc is strictly convex, so the next point is
// strictly outside the convex hull of the points before it: it is joined to
// the hull edges it sees, and Lawson flips with the canonical (perturbed)
// in-circle test restore the Delaunay property.  Because each flip is decided
// exactly and the perturbation is a consistent lifting, the result is the
// unique canonical triangulation, whatever the visiting order: collinear
// points on the hull all become vertices and no triangle is degenerate
// (a plain float library such as delaunator drops such points on grids).
//
// Layout: triangle t owns half-edges 3t, 3t+1, 3t+2; half-edge e runs from
// tri[e] to tri[next(e)], triangles are counter-clockwise, opp[e] is the twin
// half-edge or -1 on the hull.

import {orient, inCirclePerturbed} from './predicates.js';

const nextHe = (e) => (e % 3 === 2 ? e - 2 : e + 1);
const prevHe = (e) => (e % 3 === 0 ? e + 2 : e - 1);
export {nextHe, prevHe};

// Quicksort of ids by keys (insertion sort on short runs); order among equal
// keys is fixed afterwards by the exact pass.
function sortIds(ids, keys, lo, hi) {
    while (hi - lo > 20) {
        const mid = (lo + hi) >> 1;
        // median of three as pivot
        let a = keys[ids[lo]], b = keys[ids[mid]], c = keys[ids[hi]];
        const pivot = a < b ? (b < c ? b : (a < c ? c : a)) : (a < c ? a : (b < c ? c : b));
        let i = lo, j = hi;
        while (i <= j) {
            while (keys[ids[i]] < pivot) i++;
            while (keys[ids[j]] > pivot) j--;
            if (i <= j) {
                const t = ids[i]; ids[i] = ids[j]; ids[j] = t;
                i++; j--;
            }
        }
        // recurse into the smaller half, loop on the larger
        if (j - lo < hi - i) { sortIds(ids, keys, lo, j); lo = i; } else { sortIds(ids, keys, i, hi); hi = j; }
    }
    for (let i = lo + 1; i <= hi; i++) {
        const t = ids[i], k = keys[t];
        let j = i - 1;
        while (j >= lo && keys[ids[j]] > k) { ids[j + 1] = ids[j]; j--; }
        ids[j + 1] = t;
    }
}

const EXACT_KEY = 2 ** 52;
const CLUSTER_TOL = 2 ** -48; // far above the relative rounding error of dx*dx + dy*dy

/**
 * Visiting order: by exact squared distance from (cx, cy), ties broken
 * lexicographically so that duplicates end up adjacent.  Float keys sort
 * almost everything; runs of keys within rounding error of each other are
 * re-sorted exactly (an exact inversion can only hide inside such a run).
 */
function visitingOrder(X, Y, cx, cy) {
    const n = X.length;
    const keys = new Float64Array(n), ids = new Uint32Array(n);
    for (let i = 0; i < n; i++) {
        const dx = X[i] - cx, dy = Y[i] - cy;
        keys[i] = dx * dx + dy * dy;
        ids[i] = i;
    }
    sortIds(ids, keys, 0, n - 1);
    const exactKey = (i) => {
        const dx = BigInt(X[i] - cx), dy = BigInt(Y[i] - cy);
        return dx * dx + dy * dy;
    };
    const cmp = (a, b) => {
        const ka = keys[a], kb = keys[b];
        if (ka <= EXACT_KEY && kb <= EXACT_KEY) {
            // below 2^52 both keys were computed without rounding
            if (ka !== kb) return ka - kb;
        } else {
            const ea = exactKey(a), eb = exactKey(b);
            if (ea !== eb) return ea < eb ? -1 : 1;
        }
        return X[a] - X[b] || Y[a] - Y[b];
    };
    for (let i = 0; i < n;) {
        let j = i;
        while (j + 1 < n && keys[ids[j + 1]] - keys[ids[j]] <= keys[ids[j + 1]] * CLUSTER_TOL) j++;
        if (j > i) {
            const run = Array.from(ids.subarray(i, j + 1)).sort(cmp);
            ids.set(run, i);
        }
        i = j + 1;
    }
    for (let i = 1; i < n; i++) {
        const a = ids[i - 1], b = ids[i];
        if (X[a] === X[b] && Y[a] === Y[b]) {
            throw new Error(`duplicate points: ${Math.min(a, b)} and ${Math.max(a, b)} are both ` +
                `(${X[a]}, ${Y[a]})`);
        }
    }
    return ids;
}

class Sweep {
    constructor(QX, QY, cx, cy) {
        const n = QX.length;
        this.QX = QX;
        this.QY = QY;
        this.n = n;
        this.next = new Int32Array(n).fill(-1);
        this.prev = new Int32Array(n).fill(-1);
        this.hullTri = new Int32Array(n).fill(-1);
        this.hashSize = Math.max(1, Math.ceil(Math.sqrt(n)));
        this.hash = new Int32Array(this.hashSize).fill(-1);
        this.cx = cx;
        this.cy = cy;
        const maxTri = n >= 3 ? 2 * n - 5 : 0;
        this.tri = new Int32Array(3 * maxTri);
        this.opp = new Int32Array(3 * maxTri).fill(-1);
        this.len = 0; // half-edges used
        this.stack = new Int32Array(64);
        this.sp = 0;
    }

    // Pseudo-angle of the direction from the centre, bucketed: only a
    // heuristic start for the exact walk along the hull.
    hashKey(v) {
        const dx = this.QX[v] - this.cx, dy = this.QY[v] - this.cy;
        const s = Math.abs(dx) + Math.abs(dy);
        const q = s > 0 ? dx / s : 0;
        const a = (dy > 0 ? 3 - q : 1 + q) / 4;
        return Math.floor(a * this.hashSize) % this.hashSize;
    }

    hashAdd(v) { this.hash[this.hashKey(v)] = v; }

    addTriangle(a, b, c) {
        const t = this.len;
        this.tri[t] = a; this.tri[t + 1] = b; this.tri[t + 2] = c;
        this.len += 3;
        return t;
    }

    link(a, b) {
        this.opp[a] = b;
        if (b >= 0) this.opp[b] = a;
    }

    // Does point i see the hull edge v -> next(v) (strictly on its outer side)?
    sees(i, v) {
        const {QX, QY} = this, w = this.next[v];
        return orient(QX[v], QY[v], QX[w], QY[w], QX[i], QY[i]) < 0;
    }

    /** Returns false when all points are collinear (or fewer than 3). */
    run() {
        const {QX, QY, n} = this;
        if (n < 3) return false;
        let k = 2;
        while (k < n && orient(QX[0], QY[0], QX[1], QY[1], QX[k], QY[k]) === 0) k++;
        if (k === n) return false;
        this.seed(k);
        for (let i = k + 1; i < n; i++) this.insert(i);
        return true;
    }

    // Points 0..k-1 are collinear, k is off their line: fan k over the chain.
    // The line meets each fan triangle's circumcircle only at its two chain
    // vertices, so the fan is already Delaunay.
    seed(k) {
        const {QX, QY} = this;
        const chain = Array.from({length: k}, (_, i) => i).sort((a, b) => QX[a] - QX[b] || QY[a] - QY[b]);
        const f = chain[0], l = chain[k - 1];
        if (orient(QX[f], QY[f], QX[l], QY[l], QX[k], QY[k]) < 0) chain.reverse();
        let tPrev = -1;
        for (let j = 0; j + 1 < k; j++) {
            const t = this.addTriangle(chain[j], chain[j + 1], k);
            if (tPrev >= 0) this.link(t + 2, tPrev + 1); // k -> chain[j] against chain[j] -> k
            this.hullTri[chain[j]] = t; // chain[j] -> chain[j+1]
            tPrev = t;
        }
        this.hullTri[chain[k - 1]] = tPrev + 1; // chain[k-1] -> k
        this.hullTri[k] = 2; // k -> chain[0], in the first triangle
        for (let j = 0; j < k; j++) {
            this.next[chain[j]] = j + 1 < k ? chain[j + 1] : k;
            this.prev[chain[j]] = j > 0 ? chain[j - 1] : k;
            this.hashAdd(chain[j]);
        }
        this.next[k] = chain[0];
        this.prev[k] = chain[k - 1];
        this.hashAdd(k);
    }

    hullStart(i) {
        const m = this.hashSize, key = this.hashKey(i);
        for (let j = 0; j < m; j++) {
            const v = this.hash[(key + j) % m];
            if (v >= 0 && this.next[v] !== v) return v;
        }
        throw new Error('pmcdt: hull hash is empty');
    }

    push(e) {
        if (this.sp === this.stack.length) {
            const s = new Int32Array(2 * this.stack.length);
            s.set(this.stack);
            this.stack = s;
        }
        this.stack[this.sp++] = e;
    }

    insert(i) {
        const {next, prev} = this;
        // Find an edge that i sees, searching both ways from the hash start
        // (it may lie on either side of the visible chain).
        let e = this.hullStart(i);
        for (let fwd = e, bwd = e, steps = 0; ; steps++) {
            if (this.sees(i, fwd)) { e = fwd; break; }
            bwd = prev[bwd];
            if (this.sees(i, bwd)) { e = bwd; break; }
            fwd = next[fwd];
            if (steps > this.n) throw new Error('pmcdt: point inside the hull during the sweep');
        }
        while (this.sees(i, prev[e])) e = prev[e]; // first edge of the visible chain
        const first = e;

        // One triangle (v, i, next(v)) per visible edge v -> next(v).
        let tPrev = -1, tFirst = -1, v = first;
        do {
            const w = next[v];
            const t = this.addTriangle(v, i, w);
            this.link(t + 2, this.hullTri[v]); // w -> v against the old hull edge
            if (tPrev >= 0) this.link(t, tPrev + 1); // v -> i against i -> v
            else tFirst = t;
            this.push(t + 2);
            if (v !== first) next[v] = v; // v leaves the hull
            tPrev = t;
            v = w;
        } while (this.sees(i, v));
        const last = v;

        next[first] = i;
        prev[i] = first;
        next[i] = last;
        prev[last] = i;
        this.hullTri[first] = tFirst; // first -> i
        this.hullTri[i] = tPrev + 1; // i -> last
        this.hashAdd(i);
        this.hashAdd(first);
        this.legalize();
    }

    // Lawson flips around the new vertex: the stack holds half-edges whose
    // triangle has the new vertex as apex; only those can fail the test.
    legalize() {
        const {tri, opp, QX, QY} = this;
        while (this.sp > 0) {
            const e = this.stack[--this.sp];
            const o = opp[e];
            if (o < 0) continue; // hull edge
            const e1 = nextHe(e), e2 = prevHe(e), f2 = prevHe(o);
            const a = tri[e], b = tri[e1], q = tri[e2], d = tri[f2];
            if (!inCirclePerturbed(QX[a], QY[a], QX[b], QY[b], QX[q], QY[q], QX[d], QY[d])) continue;
            // Flip e (a -> b, apex q) with o (b -> a, apex d): the slots then hold
            // (d, b, q) and (q, a, d).  The quadrilateral is strictly convex
            // because d is inside the circle of (a, b, q) and across a -> b.
            const oe2 = opp[e2], of2 = opp[f2];
            tri[e] = d;
            tri[o] = q;
            this.link(e, of2);
            this.link(o, oe2);
            this.link(e2, f2);
            if (of2 < 0) this.hullTri[d] = e; // hull half-edge d -> b moved to slot e
            if (oe2 < 0) this.hullTri[q] = o; // hull half-edge q -> a moved to slot o
            this.push(e); // d -> b, apex q
            this.push(nextHe(o)); // a -> d, apex q
        }
    }
}

/**
 * Canonical Delaunay triangulation of distinct grid points.
 *
 * @param {ArrayLike<number>} X  x coordinates (integers in [0, 2^30))
 * @param {ArrayLike<number>} Y  y coordinates
 * @returns {{triangles: Int32Array, halfedges: Int32Array}} counter-clockwise
 *   triangles (3 indices each) and twin half-edges (-1 on the hull); empty
 *   when there are fewer than 3 points or all are collinear.
 * @throws {Error} on duplicate points (naming both indices)
 *
 * @example
 * delaunay([0, 4, 0, 4], [0, 0, 4, 4]).triangles  // Int32Array [0, 1, 3, 0, 3, 2] (some order)
 */
export function delaunay(X, Y) {
    const n = X.length;
    if (n === 0) return {triangles: new Int32Array(0), halfedges: new Int32Array(0)};
    let xmin = Infinity, ymin = Infinity, xmax = -Infinity, ymax = -Infinity;
    for (let i = 0; i < n; i++) {
        const x = X[i], y = Y[i];
        if (x < xmin) xmin = x;
        if (x > xmax) xmax = x;
        if (y < ymin) ymin = y;
        if (y > ymax) ymax = y;
    }
    const cx = Math.floor((xmin + xmax) / 2), cy = Math.floor((ymin + ymax) / 2);
    const order = visitingOrder(X, Y, cx, cy);
    const QX = new Float64Array(n), QY = new Float64Array(n);
    for (let i = 0; i < n; i++) {
        QX[i] = X[order[i]];
        QY[i] = Y[order[i]];
    }
    const sweep = new Sweep(QX, QY, cx, cy);
    if (!sweep.run()) return {triangles: new Int32Array(0), halfedges: new Int32Array(0)};
    const triangles = sweep.tri.subarray(0, sweep.len);
    for (let e = 0; e < triangles.length; e++) triangles[e] = order[triangles[e]];
    return {triangles, halfedges: sweep.opp.subarray(0, sweep.len)};
}
