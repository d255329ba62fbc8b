// Incremental insertion into a canonical constrained Delaunay triangulation (docs/format.md
// sections 3 and 10.2): the refinement of a progressive stream adds nodes and map edges to
// the triangulation the decoder already holds instead of triangulating every node again.
//
// The canonical triangulation is the unique one whose every edge but the constraints passes
// the perturbed in-circle test, so any sequence of exact flips that ends with all edges
// locally Delaunay reaches it: (1) the map edges that get nodes back stop being constraints
// and Lawson flips restore the property around them; (2) each new node is located by a walk,
// splits its triangle (or the edge it lies on, or joins the hull edges it sees) and Lawson
// flips around it, never across a constraint; (3) `constrain` forces in the new map edges.
// The result equals the triangulation from scratch triangle for triangle, in another order.

import {orient, inCirclePerturbed} from './predicates.js';
import {nextHe, prevHe} from './delaunay.js';

/**
 * Insert nodes `n0 .. X.length - 1` into a constrained triangulation of nodes `0 .. n0 - 1`.
 *
 * @param {ArrayLike<number>} X  x of every node, the old ones first
 * @param {ArrayLike<number>} Y  y of every node
 * @param {Int32Array} tri  the old triangles (3 node ids each, counter-clockwise), not modified
 * @param {Int32Array} opp  their twin half-edges (-1 on the hull), not modified
 * @param {Uint8Array} cons  1 on the half-edges that stay constraints
 * @param {Int32Array} freed  half-edges of edges that stop being constraints (one per edge)
 * @param {Int32Array} hint  per new node, a node near it (a walk starts there), or -1
 * @returns {{triangles: Int32Array, halfedges: Int32Array}} the triangulation of all nodes
 * @throws {Error} when a new node lies on a constraint or on a node
 */
export function insertNodes(X, Y, tri, opp, cons, freed, hint) {
    const N = X.length, n0 = N - hint.length;
    const cap = 3 * Math.max(2 * N, tri.length / 3 + 2);
    const T = new Int32Array(cap), O = new Int32Array(cap), C = new Uint8Array(cap);
    T.set(tri);
    O.set(opp);
    C.set(cons);
    const s = {X, Y, T, O, C, len: tri.length, stack: new Int32Array(64), sp: 0, seed: 1};
    const near = new Int32Array(N).fill(-1); // a triangle near each node (the walks' starts)
    for (let e = 0; e < tri.length; e++) near[tri[e]] = (e / 3) | 0;
    for (const e of freed) push(s, e);
    legalize(s);
    let last = 0;
    for (let v = n0; v < N; v++) {
        const h = hint[v - n0];
        const start = h >= 0 && near[h] >= 0 ? near[h] : last;
        last = insert(s, v, start);
        near[v] = last;
    }
    return {triangles: T.subarray(0, s.len), halfedges: O.subarray(0, s.len)};
}

function push(s, e) {
    if (s.sp === s.stack.length) {
        const grown = new Int32Array(2 * s.sp);
        grown.set(s.stack);
        s.stack = grown;
    }
    s.stack[s.sp++] = e;
}

const link = (O, a, b) => {
    O[a] = b;
    if (b >= 0) O[b] = a;
};

// Flip the edge of e0 (a -> b in (a, b, c)) with its twin (b -> a in (b, a, d)): the slots then
// hold (d, b, c) and (c, a, d), the constraint marks moving with their edges.
function flip(s, e0) {
    const {T, O, C} = s, f0 = O[e0], e2 = prevHe(e0), f2 = prevHe(f0);
    const c = T[e2], d = T[f2], oe2 = O[e2], of2 = O[f2], ce2 = C[e2], cf2 = C[f2];
    T[e0] = d;
    T[f0] = c;
    link(O, e0, of2);
    link(O, f0, oe2);
    link(O, e2, f2);
    C[e0] = cf2;
    C[f0] = ce2;
    C[e2] = C[f2] = 0;
}

// Lawson: flip every stacked edge that fails the canonical test (never a constraint), then
// stack the four edges around the flipped one.
function legalize(s) {
    const {X, Y, T, O, C} = s;
    while (s.sp > 0) {
        const e = s.stack[--s.sp], o = O[e];
        if (o < 0 || C[e]) continue;
        const a = T[e], b = T[nextHe(e)], c = T[prevHe(e)], d = T[prevHe(o)];
        if (!inCirclePerturbed(X[a], Y[a], X[b], Y[b], X[c], Y[c], X[d], Y[d])) continue;
        flip(s, e);
        push(s, e);
        push(s, nextHe(e));
        push(s, o);
        push(s, nextHe(o));
    }
}

function newTriangle(s, a, b, c) {
    const t = s.len;
    s.T[t] = a;
    s.T[t + 1] = b;
    s.T[t + 2] = c;
    s.O[t] = s.O[t + 1] = s.O[t + 2] = -1;
    s.C[t] = s.C[t + 1] = s.C[t + 2] = 0;
    s.len += 3;
    return t;
}

// Where node v lies, by a visibility walk from triangle t (the first edge tried rotates, so
// the walk cannot cycle for long; a scan of every triangle ends a walk that did).
//   {kind: 0, e}: strictly inside the triangle of e;  {kind: 1, e}: on the edge of e;
//   {kind: 2, e}: outside the hull, beyond the hull half-edge e.
function locate(s, v, t) {
    const {X, Y, T, O} = s, x = X[v], y = Y[v];
    const o3 = (e) => orient(X[T[e]], Y[T[e]], X[T[nextHe(e)]], Y[T[nextHe(e)]], x, y);
    let from = -1;
    for (let steps = 0; steps < 4 * (s.len / 3) + 64; steps++) {
        s.seed = (Math.imul(s.seed, 1103515245) + 12345) & 0x7fffffff;
        const r = s.seed % 3;
        let crossed = -1, on = -1, zeros = 0;
        for (let k = 0; k < 3; k++) {
            const e = 3 * t + (r + k) % 3;
            if (e === from) continue;
            const o = o3(e);
            if (o < 0) {
                crossed = e;
                break;
            }
            if (o === 0) {
                zeros++;
                on = e;
            }
        }
        if (crossed < 0) {
            if (from >= 0 && o3(from) === 0) {
                zeros++;
                on = from;
            }
            if (zeros >= 2) throw new Error(`node ${v} is already a node`);
            return zeros ? {kind: 1, e: on} : {kind: 0, e: 3 * t};
        }
        if (O[crossed] < 0) return {kind: 2, e: crossed};
        from = O[crossed];
        t = (from / 3) | 0;
    }
    return scan(s, v, o3);
}

function scan(s, v, o3) {
    for (let t = 0; t < s.len / 3; t++) {
        const o = [o3(3 * t), o3(3 * t + 1), o3(3 * t + 2)];
        if (o.every((z) => z >= 0)) {
            const on = o.filter((z) => z === 0).length;
            if (on >= 2) throw new Error(`node ${v} is already a node`);
            return on ? {kind: 1, e: 3 * t + o.indexOf(0)} : {kind: 0, e: 3 * t};
        }
    }
    for (let e = 0; e < s.len; e++) if (s.O[e] < 0 && o3(e) < 0) return {kind: 2, e};
    throw new Error(`node ${v} is neither in a triangle nor outside the hull`);
}

// Insert node v (found from triangle `start`); returns a triangle at v.
function insert(s, v, start) {
    const loc = locate(s, v, start);
    if (loc.kind === 0) splitTriangle(s, v, loc.e);
    else if (loc.kind === 1) splitEdge(s, v, loc.e);
    else joinHull(s, v, loc.e);
    const t = s.len / 3 - 1;
    legalize(s);
    return t;
}

// (a, b, c) becomes (a, b, v), (b, c, v), (c, a, v).
function splitTriangle(s, v, e0) {
    const {T, O, C} = s, e1 = nextHe(e0), e2 = prevHe(e0);
    const a = T[e0], b = T[e1], c = T[e2];
    const t1 = newTriangle(s, b, c, v), t2 = newTriangle(s, c, a, v);
    link(O, t1, O[e1]);
    C[t1] = C[e1];
    link(O, t2, O[e2]);
    C[t2] = C[e2];
    T[e2] = v;  // the old triangle is (a, b, v): e1 is b -> v, e2 is v -> a
    C[e1] = C[e2] = 0;
    link(O, e1, t1 + 2);      // b -> v | v -> b
    link(O, t1 + 1, t2 + 2);  // c -> v | v -> c
    link(O, t2 + 1, e2);      // a -> v | v -> a
    push(s, e0);
    push(s, t1);
    push(s, t2);
}

// v on the edge u -> w of (u, w, p), twin w -> u of (w, u, q) or the hull: four triangles
// (v, w, p), (u, v, p) and (v, u, q), (w, v, q), or the first two.
function splitEdge(s, v, e) {
    if (s.C[e]) throw new Error(`node ${v} lies on a constraint (a map edge passes through it)`);
    const o = s.O[e];
    const t1 = splitSide(s, v, e);
    if (o < 0) {
        s.O[e] = -1;
        return;
    }
    const t2 = splitSide(s, v, o);
    link(s.O, e, t2);                    // v -> w | w -> v
    link(s.O, o, t1);                    // v -> u | u -> v
}

// One side of splitEdge: the triangle (u, w, p) of e = u -> w becomes (v, w, p) in place and
// (u, v, p) new, which it returns (its v -> u slot, t, left for the caller to pair).
function splitSide(s, v, e) {
    const {T, O, C} = s;
    const n1 = nextHe(e), n2 = prevHe(e);
    const u = T[e], p = T[n2];
    const t = newTriangle(s, u, v, p);   // u -> v, v -> p, p -> u
    link(O, t + 2, O[n2]);
    C[t + 2] = C[n2];
    T[e] = v;                            // (v, w, p): e is v -> w, n2 is p -> v
    C[n2] = 0;
    link(O, t + 1, n2);
    push(s, n1);
    push(s, t + 2);
    return t;
}

// v outside the hull, beyond hull half-edge e: a triangle on every hull edge v sees.
function joinHull(s, v, e) {
    const {X, Y, T, O} = s;
    const sees = (h) => orient(X[T[h]], Y[T[h]], X[T[nextHe(h)]], Y[T[nextHe(h)]], X[v], Y[v]) < 0;
    const after = (h) => { // the hull half-edge leaving the end of h
        let g = nextHe(h);
        while (O[g] >= 0) g = nextHe(O[g]);
        return g;
    };
    const before = (h) => { // the hull half-edge arriving at the start of h
        let g = prevHe(h);
        while (O[g] >= 0) g = prevHe(O[g]);
        return g;
    };
    let first = e;
    for (let g = before(first); g !== e && sees(g); g = before(g)) first = g;
    let prev = -1;
    for (let h = first, k = 0; ; k++) {
        const nxt = after(h), a = T[h], b = T[nextHe(h)];
        const t = newTriangle(s, b, a, v); // b -> a, a -> v, v -> b
        link(O, t, h);
        if (prev >= 0) link(O, t + 1, prev + 2);
        push(s, t);
        prev = t;
        if (nxt === first || !sees(nxt)) break;
        h = nxt;
        if (k > s.len) throw new Error('the hull does not close');
    }
}
