import {test} from 'node:test';
import assert from 'node:assert/strict';
import {spawnSync} from 'node:child_process';
import {existsSync} from 'node:fs';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';
import {delaunay, nextHe, prevHe} from '../src/delaunay.js';
import {constrain} from '../src/constrained.js';
import {inCirclePerturbed} from '../src/predicates.js';
import {vertexHalfedges} from '../src/regions.js';

const repo = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const python = [process.env.PMCDT_PYTHON, join(repo, '.venv', 'bin', 'python')].find((p) => p && existsSync(p));

function lcg(seed) {
    let s = seed >>> 0;
    return () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32);
}

const hasEdge = (tri, a, b) => {
    for (let e = 0; e < tri.length; e++) if (tri[e] === a && tri[nextHe(e)] === b) return true;
    return false;
};

// Found by the hybrid fixture: the fan around a hull node stopped after one triangle when
// the first counter-clockwise step already reached the hull, so a constraint leaving the
// node through another triangle was "not found".  Every constraint from every hull node
// (to a node it does not see along an edge, with no node on the way) must go in.
test('constraints from hull nodes, whichever triangle they leave through', () => {
    for (const seed of [1, 2, 3, 4]) {
        const rnd = lcg(seed);
        const n = 40, X = new Float64Array(n), Y = new Float64Array(n);
        for (let i = 0; i < n; i++) {
            X[i] = Math.floor(rnd() * 1000);
            Y[i] = Math.floor(rnd() * 1000);
        }
        // Bottom row of nodes on the hull, like the edge of a map.
        for (let i = 0; i < 6; i++) [X[i], Y[i]] = [100 + 150 * i, 0];
        const base = delaunay(X, Y);
        const onHull = new Set();
        for (let e = 0; e < base.halfedges.length; e++) if (base.halfedges[e] < 0) onHull.add(base.triangles[e]);
        let tried = 0;
        for (const a of onHull) {
            for (let b = 0; b < n; b++) {
                if (b === a || hasEdge(base.triangles, a, b)) continue;
                let blocked = false;
                for (let k = 0; k < n && !blocked; k++) {
                    if (k === a || k === b) continue;
                    const o = (X[b] - X[a]) * (Y[k] - Y[a]) - (Y[b] - Y[a]) * (X[k] - X[a]);
                    const t = (X[k] - X[a]) * (X[b] - X[a]) + (Y[k] - Y[a]) * (Y[b] - Y[a]);
                    const len = (X[b] - X[a]) ** 2 + (Y[b] - Y[a]) ** 2;
                    blocked = o === 0 && t > 0 && t < len;
                }
                if (blocked) continue;
                const tri = base.triangles.slice(), opp = base.halfedges.slice();
                constrain(X, Y, tri, opp, [a, b]);
                assert.ok(hasEdge(tri, a, b) || hasEdge(tri, b, a), `seed ${seed}: ${a} -> ${b}`);
                tried++;
            }
        }
        assert.ok(tried > 100);
    }
});

const canonicalSet = (tri) => {
    const out = new Set();
    for (let t = 0; t < tri.length; t += 3) out.add([tri[t], tri[t + 1], tri[t + 2]].sort((a, b) => a - b).join(','));
    return out;
};

// Every constraint an edge, every other edge locally Delaunay (the definition), the twins
// and the vertex table consistent.
function checkCdt(X, Y, tri, opp, isCons, cons, vhe) {
    for (let e = 0; e < tri.length; e++) {
        const o = opp[e];
        if (o >= 0) {
            assert.equal(opp[o], e);
            assert.equal(tri[o], tri[nextHe(e)]);
            assert.equal(isCons[o], isCons[e]);
        }
        if (o < 0 || isCons[e]) continue;
        const a = tri[e], b = tri[nextHe(e)], c = tri[prevHe(e)], d = tri[prevHe(o)];
        assert.ok(!inCirclePerturbed(X[a], Y[a], X[b], Y[b], X[c], Y[c], X[d], Y[d]), `edge ${a}-${b}`);
    }
    for (let k = 0; k < cons.length; k += 2) {
        assert.ok(hasEdge(tri, cons[k], cons[k + 1]) || hasEdge(tri, cons[k + 1], cons[k]));
    }
    const hull = new Uint8Array(X.length);
    for (let e = 0; e < tri.length; e++) if (opp[e] < 0) hull[tri[e]] = 1;
    for (let v = 0; v < X.length; v++) {
        assert.equal(tri[vhe[v]], v);
        if (hull[v]) assert.equal(opp[vhe[v]], -1, `node ${v} on the hull`);
    }
}

function run(X, Y, cons) {
    const base = delaunay(X, Y);
    const tri = base.triangles.slice(), opp = base.halfedges.slice();
    const {vhe} = vertexHalfedges(tri, opp, X.length);
    const work = {crossed: 0, tests: 0, flips: 0, legal: 0, fallbacks: 0};
    const isCons = constrain(X, Y, tri, opp, cons, vhe, work);
    checkCdt(X, Y, tri, opp, isCons, cons, vhe);
    return {tri, work};
}

// Adversarial families, as for the C++ insertion: one constraint across chains bulging
// towards it, and nearly parallel long constraints between two rows (Sloan's flips in
// sorted order crossed the edges each one before left: 250,000 crossings for 1,000
// constraints).  The work per crossed edge stays bounded, the crossings near linear.
test('constraint insertion work is linear on adversarial constraints', () => {
    for (const k of [200, 800, 3200]) {
        const X = [0, k + 1], Y = [1000000, 1000000];
        for (let i = 1; i <= k; i++) {
            const t = (i * (k + 1 - i)) / (k * k);
            const d = 1 + Math.max(0, Math.trunc((0.25 - t) * 4000));
            X.push(i, i);
            Y.push(1000000 + d, 1000000 - d);
        }
        const {work} = run(Float64Array.from(X), Float64Array.from(Y), [0, 1]);
        assert.ok(work.crossed > k / 4 && work.fallbacks === 0 && work.flips === 0 && work.legal === 0);
        assert.ok(work.tests <= 4 * work.crossed, JSON.stringify(work));
    }
    for (const k of [200, 1000, 3200]) { // k / 2 parallel constraints: 500 at k = 1000
        const X = [], Y = [], cons = [];
        for (let i = 0; i < k; i++) X.push(10 * i, 10 * i + 5), Y.push(1000, 0);
        for (let i = 0; i + k / 2 < k; i++) cons.push(2 * i, 2 * (i + k / 2) + 1);
        const {work} = run(Float64Array.from(X), Float64Array.from(Y), cons);
        const n = X.length;
        assert.ok(work.crossed <= n * Math.log2(n) && work.fallbacks === 0, JSON.stringify(work));
        assert.ok(work.tests <= 4 * work.crossed && work.flips + work.legal === 0, JSON.stringify(work));
        if (k === 1000) assert.ok(work.crossed < 20000, `500 parallel: ${work.crossed} crossings`);
    }
});

// Random points with random non-crossing constraints, and nodes hanging into cavities (the
// fall-back): the same triangles as the Python decoder's constrained_delaunay, triangle for
// triangle as a set.
const REFERENCE = `
import json
import numpy as np
import pmcdt
rng = np.random.default_rng(2026)
cases = []
def case(pts, cons):
    tri = pmcdt.constrained_delaunay(pts, cons)
    cases.append({"X": pts[:, 0].tolist(), "Y": pts[:, 1].tolist(),
                  "cons": np.asarray(cons).ravel().tolist(), "tri": tri.ravel().tolist()})
# Found by a random search: the cavity of the constraint has a node hanging into it.
case(np.array([[96, 13], [68, 71], [36, 20], [73, 93], [17, 48], [24, 40], [4, 32], [25, 96],
               [2, 29], [77, 47], [38, 59], [78, 18]]), [[1, 8]])
case(np.array([[73, 26], [58, 93], [19, 19], [63, 11], [10, 94], [61, 1], [99, 34], [88, 81],
               [30, 67], [60, 67], [83, 99], [70, 74]]), [[5, 7]])
while len(cases) < 302:  # one segment among a few points: nodes often hang into its cavity
    pts = np.unique(rng.integers(0, 100, (12, 2)), axis=0)
    i, j = rng.choice(len(pts), 2, replace=False)
    ab, d = pts[j] - pts[i], pts - pts[i]
    t = (d * ab).sum(1)
    if not ((d[:, 0] * ab[1] == d[:, 1] * ab[0]) & (t > 0) & (t < (ab * ab).sum())).any():
        case(pts, [[i, j]])
for i in range(20):  # noded random graphs, some with long segments from a few hubs
    n, size = int(rng.integers(20, 200)), int(rng.choice([100, 1000, 10**6]))
    pts = np.unique(rng.integers(0, size, (n, 2)), axis=0)
    seg = rng.integers(0, len(pts), (len(pts) // 2, 2))
    if i % 2:
        seg[:, 0] = seg[:, 0] % 4
    case(*pmcdt.node_segments(pts, seg[seg[:, 0] != seg[:, 1]]))
print(json.dumps(cases))
`;

test('the same constrained triangulation as the Python decoder', {skip: python ? false : 'no Python with pmcdt (set PMCDT_PYTHON)'}, () => {
    const r = spawnSync(python, ['-c', REFERENCE], {encoding: 'utf8', maxBuffer: 1 << 28});
    assert.equal(r.status, 0, r.stderr);
    const cases = JSON.parse(r.stdout);
    assert.equal(cases.length, 322);
    let fallbacks = 0, constraints = 0;
    for (const c of cases) {
        const {tri, work} = run(Float64Array.from(c.X), Float64Array.from(c.Y), c.cons);
        assert.deepEqual(canonicalSet(tri), canonicalSet(c.tri));
        fallbacks += work.fallbacks;
        constraints += c.cons.length / 2;
    }
    assert.ok(constraints > 1000, `${constraints} constraints`);
    assert.ok(fallbacks > 0, 'no case exercised a node hanging into a cavity');
});
