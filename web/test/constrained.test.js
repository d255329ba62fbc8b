import {test} from 'node:test';
import assert from 'node:assert/strict';
import {delaunay, nextHe} from '../src/delaunay.js';
import {constrain} from '../src/constrained.js';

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
