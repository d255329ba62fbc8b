// Edges and regions of a triangulation (docs/format.md section 3), from one walk around
// every vertex in node order: flat typed arrays, no sort but of each vertex's few neighbours.

/**
 * A half-edge leaving each vertex: the hull one for a hull vertex, so that walking its fan
 * counter-clockwise meets every triangle around it.
 * @returns {{vhe: Int32Array, hull: number}} and the number of hull half-edges
 */
export function vertexHalfedges(tri, halfedges, n) {
    const vhe = new Int32Array(n).fill(-1);
    let hull = 0;
    for (let e = 0; e < tri.length; e++) {
        const v = tri[e];
        if (halfedges[e] < 0) {
            vhe[v] = e;
            hull++;
        } else if (vhe[v] < 0) {
            vhe[v] = e;
        }
    }
    return {vhe, hull};
}

/**
 * Undirected edges `(from, to)`, from < to, sorted by from then to; a representative
 * half-edge of each (its twin, if any, is `halfedges[rep]`); and the triangles in canonical
 * order (each read from its smallest vertex on, counter-clockwise, sorted lexicographically).
 * Both orders come from one counter-clockwise walk around each vertex v: its neighbours
 * w > v, sorted, give its edges, and the triangles (v, w, x) with w, x > v in that order.
 * @param {Int32Array} tri        3 vertex indices per triangle
 * @param {Int32Array} halfedges  twin half-edge or -1
 * @param {number} n              number of nodes (every one a vertex of the triangulation)
 * @param {{vhe: Int32Array, hull: number}} [vertices]  `vertexHalfedges` of the mesh
 * @returns {{edges: Int32Array, rep: Int32Array, order: Int32Array}}
 */
export function sortedEdges(tri, halfedges, n, vertices = vertexHalfedges(tri, halfedges, n)) {
    const m = tri.length, M = m / 3;
    if (m === 0) return {edges: new Int32Array(0), rep: new Int32Array(0), order: new Int32Array(0)};
    const {vhe, hull} = vertices;
    const E = (m + hull) / 2;
    const edges = new Int32Array(2 * E), rep = new Int32Array(E), order = new Int32Array(M);
    let cap = 64, nbW = new Int32Array(cap), nbE = new Int32Array(cap), nbT = new Int32Array(cap);
    let j = 0, tp = 0;
    for (let v = 0; v < n; v++) {
        const start = vhe[v];
        if (start < 0) throw new Error(`node ${v} is no vertex of the triangulation`);
        let e = start, k = 0;
        for (;;) {
            if (k + 2 > cap) {
                cap *= 2;
                nbW = grow(nbW, cap); nbE = grow(nbE, cap); nbT = grow(nbT, cap);
            }
            const w = tri[e % 3 === 2 ? e - 2 : e + 1], p = e % 3 === 0 ? e + 2 : e - 1;
            if (w > v) {
                nbW[k] = w;
                nbE[k] = e;
                nbT[k++] = tri[p] > v ? (e / 3) | 0 : -1; // v is the triangle's smallest vertex
            }
            const o = halfedges[p];
            if (o < 0) { // v on the hull: the last neighbour, through p (w' -> v)
                if (tri[p] > v) {
                    nbW[k] = tri[p];
                    nbE[k] = p;
                    nbT[k++] = -1;
                }
                break;
            }
            e = o;
            if (e === start) break;
        }
        if (k <= 24) {
            for (let i = 1; i < k; i++) {
                const w = nbW[i], h = nbE[i], t = nbT[i];
                let q = i - 1;
                while (q >= 0 && nbW[q] > w) { nbW[q + 1] = nbW[q]; nbE[q + 1] = nbE[q]; nbT[q + 1] = nbT[q]; q--; }
                nbW[q + 1] = w; nbE[q + 1] = h; nbT[q + 1] = t;
            }
        } else {
            sortFan(nbW, nbE, nbT, k);
        }
        for (let i = 0; i < k; i++, j++) {
            edges[2 * j] = v;
            edges[2 * j + 1] = nbW[i];
            rep[j] = nbE[i];
            if (nbT[i] >= 0) order[tp++] = nbT[i];
        }
    }
    if (j !== E || tp !== M) throw new Error('the triangulation is not a planar mesh');
    return {edges, rep, order};
}

function grow(a, cap) {
    const b = new Int32Array(cap);
    b.set(a);
    return b;
}

// A large fan (rare: a vertex of high degree), sorted by neighbour.
function sortFan(nbW, nbE, nbT, k) {
    const idx = Array.from({length: k}, (_, i) => i).sort((a, b) => nbW[a] - nbW[b]);
    const w = idx.map((i) => nbW[i]), e = idx.map((i) => nbE[i]), t = idx.map((i) => nbT[i]);
    nbW.set(w);
    nbE.set(e);
    nbT.set(t);
}

/** The bit of every half-edge from the bit of every edge (`rep` as `sortedEdges` gives it). */
export function halfedgeBits(bits, rep, halfedges) {
    const out = new Uint8Array(halfedges.length);
    for (let j = 0; j < rep.length; j++) {
        const b = bits[j], e = rep[j], o = halfedges[e];
        out[e] = b;
        if (o >= 0) out[o] = b;
    }
    return out;
}

/**
 * Regions: classes of triangles connected across edges whose bit is 0, numbered in the
 * canonical order of their first triangle (`order`, as `sortedEdges` gives it).
 * @param {Uint8Array} heBit  the bit of every half-edge
 * @returns {{region: Int32Array, count: number}}
 */
export function labelRegions(halfedges, heBit, order) {
    const M = order.length;
    const region = new Int32Array(M).fill(-1);
    const stack = new Int32Array(M);
    let count = 0;
    for (let s = 0; s < M; s++) {
        const seed = order[s];
        if (region[seed] >= 0) continue;
        region[seed] = count;
        let sp = 0;
        stack[sp++] = seed;
        while (sp > 0) {
            const t = stack[--sp];
            for (let e = 3 * t; e < 3 * t + 3; e++) {
                if (heBit[e]) continue;
                const o = halfedges[e];
                if (o < 0) continue;
                const u = (o / 3) | 0;
                if (region[u] < 0) {
                    region[u] = count;
                    stack[sp++] = u;
                }
            }
        }
        count++;
    }
    return {region, count};
}
