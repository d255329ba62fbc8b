// Incremental insertion (src/insert.js) against the triangulation from scratch: random grid
// points (cocircular and collinear on purpose), constraints that are not Delaunay edges, some
// of them freed, the new nodes inserted in random orders; the triangles must be the same.
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {delaunay} from '../src/delaunay.js';
import {constrain} from '../src/constrained.js';
import {vertexHalfedges} from '../src/regions.js';
import {insertNodes} from '../src/insert.js';
import {orient} from '../src/predicates.js';

function rng(seed) {
    let s = seed >>> 0;
    return () => {
        s = (s + 0x6d2b79f5) >>> 0;
        let t = s;
        t = Math.imul(t ^ (t >>> 15), t | 1);
        t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
        return ((t ^ (t >>> 14)) >>> 0) / 2 ** 32;
    };
}

const triangleSet = (X, Y, tri) => {
    const out = [];
    for (let t = 0; t < tri.length; t += 3) {
        const k = [0, 1, 2].map((i) => `${X[tri[t + i]]},${Y[tri[t + i]]}`).sort();
        out.push(k.join(' '));
    }
    return out.sort();
};

// Whether segment (a, b) holds point p strictly inside.
const holds = (X, Y, a, b, p) => orient(X[a], Y[a], X[b], Y[b], X[p], Y[p]) === 0 &&
    Math.min(X[a], X[b]) <= X[p] && X[p] <= Math.max(X[a], X[b]) &&
    Math.min(Y[a], Y[b]) <= Y[p] && Y[p] <= Math.max(Y[a], Y[b]) && p !== a && p !== b;

function edgesOf(tri) {
    const out = [];
    for (let e = 0; e < tri.length; e++) {
        const a = tri[e], b = tri[e % 3 === 2 ? e - 2 : e + 1];
        if (a < b) out.push([a, b]);
    }
    return out;
}

function halfedgeOf(tri, a, b) {
    for (let e = 0; e < tri.length; e++) {
        const u = tri[e], w = tri[e % 3 === 2 ? e - 2 : e + 1];
        if ((u === a && w === b) || (u === b && w === a)) return e;
    }
    return -1;
}

function trial(seed) {
    const r = rng(seed), side = 3 + Math.floor(r() * 12), n = 6 + Math.floor(r() * 60);
    const seen = new Set(), X = [], Y = [];
    while (X.length < Math.min(n, side * side)) {
        const x = Math.floor(r() * side) * 1000, y = Math.floor(r() * side) * 1000, k = `${x},${y}`;
        if (!seen.has(k)) {
            seen.add(k);
            X.push(x);
            Y.push(y);
        }
    }
    const N = X.length, n0 = Math.max(3, Math.floor(N * (0.2 + 0.6 * r())));
    const oX = X.slice(0, n0), oY = Y.slice(0, n0);
    const old = delaunay(oX, oY);
    if (old.triangles.length === 0) return false;
    // Old constraints: edges of the Delaunay triangulation of a few old nodes, through no node.
    const m0 = Math.max(3, Math.floor(n0 / 2)), sub = delaunay(oX.slice(0, m0), oY.slice(0, m0));
    const cons = edgesOf(sub.triangles).filter(([a, b]) => r() < 0.6 &&
        !X.some((_, p) => holds(X, Y, a, b, p)));
    const tri = Int32Array.from(old.triangles), opp = Int32Array.from(old.halfedges);
    const oldMarks = constrain(oX, oY, tri, opp, cons.flat());
    // Kept constraints stay; the others are freed.
    const kept = [], freed = [], marks = new Uint8Array(tri.length);
    for (const [a, b] of cons) {
        const e = halfedgeOf(tri, a, b);
        assert.ok(e >= 0 && oldMarks[e]);
        if (r() < 0.5) {
            kept.push(a, b);
            marks[e] = 1;
            if (opp[e] >= 0) marks[opp[e]] = 1;
        } else {
            freed.push(e);
        }
    }
    // The new nodes in a random order.
    const perm = Array.from({length: N - n0}, (_, i) => n0 + i);
    for (let i = perm.length - 1; i > 0; i--) {
        const j = Math.floor(r() * (i + 1));
        [perm[i], perm[j]] = [perm[j], perm[i]];
    }
    const PX = [...oX, ...perm.map((i) => X[i])], PY = [...oY, ...perm.map((i) => Y[i])];
    const hint = Int32Array.from(perm, () => (r() < 0.5 ? Math.floor(r() * n0) : -1));
    const scratch = delaunay(PX, PY);
    const sT = Int32Array.from(scratch.triangles), sO = Int32Array.from(scratch.halfedges);
    const mesh = insertNodes(PX, PY, tri, opp, marks, Int32Array.from(freed), hint);
    try {
        constrain(PX, PY, sT, sO, kept);
    } catch {
        return false; // a kept constraint through a new node: the decoder rejects such input
    }
    constrain(PX, PY, mesh.triangles, mesh.halfedges, kept,
        vertexHalfedges(mesh.triangles, mesh.halfedges, PX.length).vhe);
    assert.deepEqual(triangleSet(PX, PY, mesh.triangles), triangleSet(PX, PY, sT), `seed ${seed}`);
    for (let e = 0; e < mesh.halfedges.length; e++) {
        const o = mesh.halfedges[e];
        if (o >= 0) assert.equal(mesh.halfedges[o], e, `seed ${seed}: twins`);
    }
    return true;
}

test('inserting nodes in random orders gives the triangulation from scratch', () => {
    let checked = 0;
    for (let seed = 1; seed <= 400; seed++) if (trial(seed)) checked++;
    assert.ok(checked > 300, `${checked} trials checked`);
});

test('a node on a constraint is refused', () => {
    const X = [0, 10, 10, 0, 5], Y = [0, 0, 10, 10, 5];
    const d = delaunay(X.slice(0, 4), Y.slice(0, 4));
    const tri = Int32Array.from(d.triangles), opp = Int32Array.from(d.halfedges);
    const e = halfedgeOf(tri, 0, 2) >= 0 ? halfedgeOf(tri, 0, 2) : halfedgeOf(tri, 1, 3);
    const marks = new Uint8Array(tri.length);
    marks[e] = marks[opp[e]] = 1;
    assert.throws(() => insertNodes(X, Y, tri, opp, marks, new Int32Array(0), Int32Array.of(-1)),
        /lies on a constraint/);
});
