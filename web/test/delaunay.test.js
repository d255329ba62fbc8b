import {test} from 'node:test';
import assert from 'node:assert/strict';
import {orient, incircleSign, inCirclePerturbed, orientBig, incircleBig} from '../src/predicates.js';
import {delaunay} from '../src/delaunay.js';
import {checkCanonical} from '../testlib/helpers.js';

const sgn = (v) => (v > 0n ? 1 : v < 0n ? -1 : 0);

function lcg(seed) {
    let s = seed >>> 0;
    return () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32);
}

// The perturbation rule of docs/format.md section 3, in BigInt, written
// independently of src/predicates.js.
function perturbedBig(P, a, b, c, d) {
    const [ax, ay] = P[a], [bx, by] = P[b], [cx, cy] = P[c], [dx, dy] = P[d];
    const det = incircleBig(ax, ay, bx, by, cx, cy, dx, dy);
    if (det !== 0n) return det > 0n;
    const pts = [[ax, ay, 'a'], [bx, by, 'b'], [cx, cy, 'c'], [dx, dy, 'd']];
    pts.sort((p, q) => q[0] - p[0] || q[1] - p[1]);
    for (const [, , m] of pts) {
        if (m === 'd') return false;
        const o = m === 'c' ? orientBig(ax, ay, bx, by, dx, dy)
            : m === 'b' ? orientBig(ax, ay, dx, dy, cx, cy) : orientBig(dx, dy, bx, by, cx, cy);
        if (o !== 0n) return o > 0n;
    }
    return false;
}

test('orient and incircle signs are exact, with the format\'s conventions', () => {
    assert.ok(orient(0, 0, 4, 0, 0, 4) > 0); // counter-clockwise
    assert.ok(incircleSign(0, 0, 4, 0, 0, 4, 1, 1) > 0); // inside
    assert.equal(incircleSign(0, 0, 4, 0, 0, 4, 4, 4), 0); // cocircular
    const rnd = lcg(7);
    const big = 2 ** 30 - 1;
    for (let i = 0; i < 20000; i++) {
        // Near-degenerate large inputs: points on a common line or circle, perturbed by a unit.
        const cx = Math.floor(rnd() * big), cy = Math.floor(rnd() * big);
        const r = Math.floor(rnd() * 2 ** 28);
        const pts = [];
        for (let k = 0; k < 4; k++) {
            const t = rnd() * 2 * Math.PI;
            let x = Math.round(cx + r * Math.cos(t)), y = Math.round(cy + r * Math.sin(t));
            if (i % 3 === 0) { x = Math.round(cx + (k - 1.5) * 1e7); y = Math.round(cy + (k - 1.5) * 3e6); }
            if (i % 5 === 0) { x = (cx % 1000) + 3 * k; y = (cy % 1000) + 4 * k * k; }
            pts.push([Math.min(big, Math.max(0, x + (rnd() < 0.3 ? 1 : 0))), Math.min(big, Math.max(0, y))]);
        }
        const [[ax, ay], [bx, by], [cx2, cy2], [dx, dy]] = pts;
        assert.equal(Math.sign(orient(ax, ay, bx, by, cx2, cy2)) + 0, sgn(orientBig(ax, ay, bx, by, cx2, cy2)));
        assert.equal(Math.sign(incircleSign(ax, ay, bx, by, cx2, cy2, dx, dy)) + 0,
            sgn(incircleBig(ax, ay, bx, by, cx2, cy2, dx, dy)));
    }
});

test('orient is exact where its products come near 2^53 (the exact-integer shortcut)', () => {
    const rnd = lcg(11);
    for (let i = 0; i < 20000; i++) {
        // q - p = (a, b), r - p = k (a, b) + a unit or none: collinear or nearly, the products
        // of (a, b) and k (a, b) around 2^53 in magnitude.
        const a = 2 ** 26 + Math.floor(rnd() * 2 ** 26), b = Math.floor(rnd() * 2 ** 27);
        const k = 0.5 + rnd(), px = Math.floor(rnd() * 2 ** 20), py = Math.floor(rnd() * 2 ** 20);
        const qx = Math.min(2 ** 30 - 1, px + a), qy = Math.min(2 ** 30 - 1, py + b);
        const rx = Math.min(2 ** 30 - 1, px + Math.round(k * a)) + (i % 3 === 0 ? 1 : 0);
        const ry = Math.min(2 ** 30 - 1, py + Math.round(k * b)) - (i % 5 === 0 ? 1 : 0);
        assert.equal(Math.sign(orient(px, py, qx, qy, rx, ry)) + 0, sgn(orientBig(px, py, qx, qy, rx, ry)));
    }
    // Determinant exactly +-1 with products of 2^54 to 2^58, where doubles round them: (c, d)
    // solves a d - b c = 1 (extended Euclid), so (0, 0), (a, b), (c, d) turn counter-clockwise.
    const egcd = (x, y) => (y === 0n ? [x, 1n, 0n] : (([g, s, t]) => [g, t, s - (x / y) * t])(egcd(y, x % y)));
    let checked = 0;
    for (let i = 0; checked < 2000; i++) {
        const a = BigInt(2 ** 27 + Math.floor(rnd() * 2 ** 29)), b = BigInt(2 ** 27 + Math.floor(rnd() * 2 ** 29));
        const [g, s0, t0] = egcd(a, b); // a s0 + b t0 = 1: d = s0, c = -t0, shifted along (a, b)
        if (g !== 1n) continue;
        let d = s0, c = -t0;
        const shift = -c / a + (c < 0n ? 1n : 0n);
        c += shift * a;
        d += shift * b;
        if (c < 0n || d < 0n || c >= 2n ** 30n || d >= 2n ** 30n) continue;
        assert.equal(a * d - b * c, 1n);
        assert.equal(orient(0, 0, Number(a), Number(b), Number(c), Number(d)), 1);
        assert.equal(orient(0, 0, Number(c), Number(d), Number(a), Number(b)), -1);
        checked++;
    }
});

test('the perturbed in-circle test follows the rule on cocircular grid quads', () => {
    // All 4-subsets of the lattice points on circles x^2 + y^2 = 25 and 65 (many cocircular).
    for (const [r2, ox, oy] of [[25, 100, 100], [65, 2 ** 30 - 100, 50], [5, 7, 2 ** 29]]) {
        const P = [];
        const r = Math.ceil(Math.sqrt(r2));
        for (let x = -r; x <= r; x++) for (let y = -r; y <= r; y++) if (x * x + y * y === r2) P.push([ox + x, oy + y]);
        for (let a = 0; a < P.length; a++) for (let b = 0; b < P.length; b++) for (let c = 0; c < P.length; c++) {
            if (new Set([a, b, c]).size < 3) continue;
            if (orientBig(...P[a], ...P[b], ...P[c]) <= 0n) continue;
            for (let d = 0; d < P.length; d++) {
                if (d === a || d === b || d === c) continue;
                assert.equal(inCirclePerturbed(...P[a], ...P[b], ...P[c], ...P[d]), perturbedBig(P, a, b, c, d));
            }
        }
    }
});

function canonical(X, Y) {
    const {triangles} = delaunay(X, Y);
    const P = X.map((x, i) => [x, Y[i]]);
    checkCanonical(X, Y, triangles, (a, b, c, d) => perturbedBig(P, a, b, c, d));
    return triangles;
}

const triangleSet = (tri, relabel = (v) => v) => {
    const out = [];
    for (let t = 0; t < tri.length / 3; t++) {
        out.push([tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]].map(relabel).sort((a, b) => a - b).join(','));
    }
    return out.sort();
};

test('grids, collinear chains and cocircular rings give the canonical triangulation', () => {
    const cases = [];
    const grid = (w, h, s = 1, ox = 0, oy = 0) => {
        const X = [], Y = [];
        for (let i = 0; i < w; i++) for (let j = 0; j < h; j++) { X.push(ox + i * s); Y.push(oy + j * s); }
        return [X, Y];
    };
    cases.push(grid(2, 2), grid(7, 5), grid(12, 12, 3, 1000, 2 ** 29), grid(2, 9), grid(3, 40));
    // A collinear chain plus one point off it (the seed fan), and a long hull edge with points on it.
    cases.push([[0, 1, 2, 3, 4, 5, 6, 3], [0, 0, 0, 0, 0, 0, 0, 1]]);
    cases.push([[0, 10, 20, 30, 40, 40, 0, 20], [0, 0, 0, 0, 0, 40, 40, 20]]);
    // Lattice points on concentric circles (exactly cocircular sets), far from the origin.
    const X = [], Y = [];
    for (const r2 of [25, 50, 65, 325, 1105]) {
        const r = Math.ceil(Math.sqrt(r2));
        for (let x = -r; x <= r; x++) for (let y = -r; y <= r; y++) {
            if (x * x + y * y === r2) { X.push(2 ** 30 - 2000 + x); Y.push(2 ** 30 - 2000 + y); }
        }
    }
    cases.push([X, Y]);
    const rnd = lcg(3);
    for (const span of [20, 1000, 2 ** 30]) {
        const seen = new Set(), RX = [], RY = [];
        for (let i = 0; i < 600; i++) {
            const x = Math.floor(rnd() * span), y = Math.floor(rnd() * span);
            if (seen.has(`${x},${y}`)) continue;
            seen.add(`${x},${y}`);
            RX.push(x);
            RY.push(y);
        }
        cases.push([RX, RY]);
    }
    for (const [X, Y] of cases) {
        const tri = canonical(X, Y);
        // The triangulation does not depend on the input order.
        const n = X.length, perm = Array.from({length: n}, (_, i) => i);
        for (let i = n - 1; i > 0; i--) { const j = Math.floor(rnd() * (i + 1)); [perm[i], perm[j]] = [perm[j], perm[i]]; }
        const tri2 = delaunay(perm.map((i) => X[i]), perm.map((i) => Y[i])).triangles;
        assert.deepEqual(triangleSet(tri2, (v) => perm[v]), triangleSet(tri));
    }
});

test('degenerate inputs: fewer than three points, all collinear, duplicates', () => {
    assert.equal(delaunay([], []).triangles.length, 0);
    assert.equal(delaunay([1, 2], [1, 2]).triangles.length, 0);
    assert.equal(delaunay([0, 1, 2, 3, 9], [0, 2, 4, 6, 18]).triangles.length, 0);
    assert.throws(() => delaunay([0, 5, 9, 5], [0, 5, 1, 5]), /duplicate points: 1 and 3 are both \(5, 5\)/);
    // Duplicates far from the centre (rounded float distances) are found too.
    assert.throws(() => delaunay([0, 2 ** 30 - 1, 123456789, 2 ** 30 - 1], [0, 2 ** 30 - 1, 7, 2 ** 30 - 1]),
        /duplicate points: 1 and 3/);
});
