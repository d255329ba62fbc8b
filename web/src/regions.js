// Edges and regions of a triangulation (docs/format.md section 3).

/**
 * Undirected edges `(from, to)`, from < to, sorted by from then to, and the
 * edge index of every half-edge.
 * @param {Int32Array} tri        3 vertex indices per triangle
 * @param {Int32Array} halfedges  twin half-edge or -1
 * @param {number} n              number of nodes
 * @returns {{edges: Int32Array, heEdge: Int32Array}}
 */
export function sortedEdges(tri, halfedges, n) {
    const m = tri.length;
    // One representative half-edge per edge: the hull ones and the larger twin.
    const start = new Int32Array(n + 1);
    let count = 0;
    for (let e = 0; e < m; e++) {
        const o = halfedges[e];
        if (o < 0 || o < e) {
            const a = tri[e], b = tri[e % 3 === 2 ? e - 2 : e + 1];
            start[(a < b ? a : b) + 1]++;
            count++;
        }
    }
    for (let v = 0; v < n; v++) start[v + 1] += start[v];
    const fill = start.slice(0, n);
    const to = new Int32Array(count), rep = new Int32Array(count);
    for (let e = 0; e < m; e++) {
        const o = halfedges[e];
        if (o < 0 || o < e) {
            const a = tri[e], b = tri[e % 3 === 2 ? e - 2 : e + 1];
            const j = fill[a < b ? a : b]++;
            to[j] = a < b ? b : a;
            rep[j] = e;
        }
    }
    // Sort each bucket by `to` (buckets are vertex degrees: mostly tiny).
    const idx = [];
    for (let v = 0; v < n; v++) {
        const lo = start[v], hi = start[v + 1];
        if (hi - lo <= 24) {
            for (let i = lo + 1; i < hi; i++) {
                const t = to[i], r = rep[i];
                let j = i - 1;
                while (j >= lo && to[j] > t) { to[j + 1] = to[j]; rep[j + 1] = rep[j]; j--; }
                to[j + 1] = t;
                rep[j + 1] = r;
            }
        } else {
            idx.length = 0;
            for (let i = lo; i < hi; i++) idx.push(i);
            idx.sort((a, b) => to[a] - to[b]);
            const t2 = idx.map((i) => to[i]), r2 = idx.map((i) => rep[i]);
            to.set(t2, lo);
            rep.set(r2, lo);
        }
    }
    const edges = new Int32Array(2 * count), heEdge = new Int32Array(m);
    for (let v = 0; v < n; v++) {
        for (let j = start[v]; j < start[v + 1]; j++) {
            edges[2 * j] = v;
            edges[2 * j + 1] = to[j];
            const e = rep[j], o = halfedges[e];
            heEdge[e] = j;
            if (o >= 0) heEdge[o] = j;
        }
    }
    return {edges, heEdge};
}

/**
 * Triangles in canonical order: each rotated to start at its smallest index
 * (orientation kept), then sorted lexicographically.
 * @returns {Int32Array} triangle ids in that order
 */
export function canonicalTriangleOrder(tri, n) {
    const M = tri.length / 3;
    const A = new Int32Array(M), B = new Int32Array(M), C = new Int32Array(M);
    const start = new Int32Array(n + 1);
    for (let t = 0; t < M; t++) {
        const v0 = tri[3 * t], v1 = tri[3 * t + 1], v2 = tri[3 * t + 2];
        const r = v0 < v1 ? (v0 < v2 ? 0 : 2) : (v1 < v2 ? 1 : 2);
        A[t] = tri[3 * t + r];
        B[t] = tri[3 * t + (r + 1) % 3];
        C[t] = tri[3 * t + (r + 2) % 3];
        start[A[t] + 1]++;
    }
    for (let v = 0; v < n; v++) start[v + 1] += start[v];
    const fill = start.slice(0, n), order = new Int32Array(M);
    for (let t = 0; t < M; t++) order[fill[A[t]]++] = t;
    // Within a bucket (same first vertex), sort by (second, third).
    const less = (s, t) => B[s] < B[t] || (B[s] === B[t] && C[s] < C[t]);
    for (let v = 0; v < n; v++) {
        const lo = start[v], hi = start[v + 1];
        if (hi - lo <= 24) {
            for (let i = lo + 1; i < hi; i++) {
                const t = order[i];
                let j = i - 1;
                while (j >= lo && less(t, order[j])) { order[j + 1] = order[j]; j--; }
                order[j + 1] = t;
            }
        } else {
            const run = Array.from(order.subarray(lo, hi)).sort((s, t) => B[s] - B[t] || C[s] - C[t]);
            order.set(run, lo);
        }
    }
    return order;
}

/**
 * Regions: classes of triangles connected across edges whose bit is 0,
 * numbered in the canonical order of their first triangle.
 * @returns {{region: Int32Array, count: number}}
 */
export function labelRegions(tri, halfedges, heEdge, bits, n) {
    const M = tri.length / 3;
    const order = canonicalTriangleOrder(tri, n);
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
            for (let k = 0; k < 3; k++) {
                const e = 3 * t + k;
                if (bits[heEdge[e]]) continue;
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
