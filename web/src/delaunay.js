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

// Pseudo-angle of (dx, dy) in [0, 1), bucketed: only a heuristic start for the exact walk
// along the hull.
function hashKey(dx, dy, size) {
    const s = Math.abs(dx) + Math.abs(dy);
    const q = s > 0 ? dx / s : 0;
    const k = Math.floor(((dy > 0 ? 3 - q : 1 + q) / 4) * size);
    return k < size ? k : k - size;
}

/**
 * The sweep over points already in visiting order: returns {tri, opp, len} (len: half-edges
 * used), or null when all points are collinear (or fewer than 3).  State lives in typed arrays
 * and locals, with no per-triangle object: this is the decoder's hot loop.
 */
function sweep(QX, QY, cx, cy) {
    const n = QX.length;
    if (n < 3) return null;
    let k = 2;
    while (k < n && orient(QX[0], QY[0], QX[1], QY[1], QX[k], QY[k]) === 0) k++;
    if (k === n) return null;
    const next = new Int32Array(n), prev = new Int32Array(n), hullTri = new Int32Array(n);
    const hashSize = Math.max(1, Math.ceil(Math.sqrt(n)));
    const hash = new Int32Array(hashSize).fill(-1);
    const maxTri = 2 * n - 5;
    const tri = new Int32Array(3 * maxTri), opp = new Int32Array(3 * maxTri);
    const st = {stack: new Int32Array(256)};
    let len = 0;

    // Points 0..k-1 are collinear, k is off their line: fan k over the chain.  The line meets
    // each fan triangle's circumcircle only at its two chain vertices: the fan is Delaunay.
    const chain = Array.from({length: k}, (_, i) => i).sort((a, b) => QX[a] - QX[b] || QY[a] - QY[b]);
    {
        const f = chain[0], l = chain[k - 1];
        if (orient(QX[f], QY[f], QX[l], QY[l], QX[k], QY[k]) < 0) chain.reverse();
    }
    let tPrev = -1;
    for (let j = 0; j + 1 < k; j++) {
        const t = len;
        tri[t] = chain[j]; tri[t + 1] = chain[j + 1]; tri[t + 2] = k;
        opp[t] = opp[t + 1] = opp[t + 2] = -1;
        len += 3;
        if (tPrev >= 0) { opp[t + 2] = tPrev + 1; opp[tPrev + 1] = t + 2; } // k -> chain[j] | chain[j] -> k
        hullTri[chain[j]] = t; // chain[j] -> chain[j+1]
        tPrev = t;
    }
    hullTri[chain[k - 1]] = tPrev + 1; // chain[k-1] -> k
    hullTri[k] = 2; // k -> chain[0], in the first triangle
    for (let j = 0; j < k; j++) {
        const v = chain[j];
        next[v] = j + 1 < k ? chain[j + 1] : k;
        prev[v] = j > 0 ? chain[j - 1] : k;
        hash[hashKey(QX[v] - cx, QY[v] - cy, hashSize)] = v;
    }
    next[k] = chain[0];
    prev[k] = chain[k - 1];
    hash[hashKey(QX[k] - cx, QY[k] - cy, hashSize)] = k;

    for (let i = k + 1; i < n; i++) {
        const x = QX[i], y = QY[i];
        // A hull vertex near i's direction, then an edge v -> next(v) that i sees (strictly
        // on its outer side), searching both ways (it may lie on either side of the start).
        const key = hashKey(x - cx, y - cy, hashSize);
        let e = -1;
        for (let j = 0; j < hashSize; j++) {
            const v = hash[key + j < hashSize ? key + j : key + j - hashSize];
            if (v >= 0 && next[v] !== v) { e = v; break; }
        }
        if (e < 0) throw new Error('pmcdt: hull hash is empty');
        for (let fwd = e, bwd = e, steps = 0; ; steps++) {
            let w = next[fwd];
            if (orient(QX[fwd], QY[fwd], QX[w], QY[w], x, y) < 0) { e = fwd; break; }
            bwd = prev[bwd];
            w = next[bwd];
            if (orient(QX[bwd], QY[bwd], QX[w], QY[w], x, y) < 0) { e = bwd; break; }
            fwd = next[fwd];
            if (steps > n) throw new Error('pmcdt: point inside the hull during the sweep');
        }
        // Back to the first edge of the visible chain.
        for (;;) {
            const p = prev[e];
            if (!(orient(QX[p], QY[p], QX[e], QY[e], x, y) < 0)) break;
            e = p;
        }
        const first = e;
        // One triangle (v, i, next(v)) per visible edge v -> next(v).
        let sp = 0, tFirst = -1, v = first;
        tPrev = -1;
        let stack = st.stack;
        for (;;) {
            const w = next[v];
            const t = len;
            tri[t] = v; tri[t + 1] = i; tri[t + 2] = w;
            len += 3;
            const h = hullTri[v]; // w -> v against the old hull edge
            opp[t + 2] = h;
            opp[h] = t + 2;
            if (tPrev >= 0) { opp[t] = tPrev + 1; opp[tPrev + 1] = t; } // v -> i against i -> v
            else { tFirst = t; opp[t] = -1; }
            opp[t + 1] = -1;
            if (sp === stack.length) { stack = grow(stack); st.stack = stack; }
            stack[sp++] = t + 2;
            if (v !== first) next[v] = v; // v leaves the hull
            tPrev = t;
            v = w;
            const u = next[v];
            if (!(orient(QX[v], QY[v], QX[u], QY[u], x, y) < 0)) break;
        }
        next[first] = i;
        prev[i] = first;
        next[i] = v;
        prev[v] = i;
        hullTri[first] = tFirst; // first -> i
        hullTri[i] = tPrev + 1; // i -> last
        hash[key] = i;
        hash[hashKey(QX[first] - cx, QY[first] - cy, hashSize)] = first;
        legalize(QX, QY, tri, opp, hullTri, st, sp);
    }
    return {tri, opp, len};
}

function grow(stack) {
    const s = new Int32Array(2 * stack.length);
    s.set(stack);
    return s;
}

// Lawson flips around the new vertex: the stack holds half-edges whose triangle has the new
// vertex as apex; only those can fail the test.
function legalize(QX, QY, tri, opp, hullTri, st, sp) {
    let stack = st.stack;
    while (sp > 0) {
        const e = stack[--sp];
        const o = opp[e];
        if (o < 0) continue; // hull edge
        const e1 = e % 3 === 2 ? e - 2 : e + 1, e2 = e % 3 === 0 ? e + 2 : e - 1;
        const f2 = o % 3 === 0 ? o + 2 : o - 1;
        const a = tri[e], b = tri[e1], q = tri[e2], d = tri[f2];
        if (!inCirclePerturbed(QX[a], QY[a], QX[b], QY[b], QX[q], QY[q], QX[d], QY[d])) continue;
        // Flip e (a -> b, apex q) with o (b -> a, apex d): the slots then hold (d, b, q) and
        // (q, a, d).  The quadrilateral is strictly convex: d is inside the circle of
        // (a, b, q) and across a -> b.
        const oe2 = opp[e2], of2 = opp[f2];
        tri[e] = d;
        tri[o] = q;
        opp[e] = of2;
        if (of2 >= 0) opp[of2] = e; else hullTri[d] = e; // hull half-edge d -> b now in slot e
        opp[o] = oe2;
        if (oe2 >= 0) opp[oe2] = o; else hullTri[q] = o; // hull half-edge q -> a now in slot o
        opp[e2] = f2;
        opp[f2] = e2;
        if (sp + 2 > stack.length) { stack = grow(stack); st.stack = stack; }
        stack[sp++] = e; // d -> b, apex q
        stack[sp++] = o % 3 === 2 ? o - 2 : o + 1; // a -> d, apex q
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
    const r = sweep(QX, QY, cx, cy);
    if (r === null) return {triangles: new Int32Array(0), halfedges: new Int32Array(0)};
    const triangles = r.tri.subarray(0, r.len);
    for (let e = 0; e < triangles.length; e++) triangles[e] = order[triangles[e]];
    return {triangles, halfedges: r.opp.subarray(0, r.len)};
}
