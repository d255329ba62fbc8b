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
 * Regions: classes of triangles connected across edges whose bit is 0,
 * numbered in the canonical order of their first triangle.
 *
 * The fill runs in index order and keeps each region's least triangle (in
 * canonical order); the regions are then numbered by it.  That is the
 * numbering of a fill seeded in canonical order (regions are disjoint, so each
 * is first met at its least triangle) without sorting every triangle.
 * @returns {{region: Int32Array, count: number}}
 */
export function labelRegions(tri, halfedges, heEdge, bits, n) {
    const M = tri.length / 3;
    const region = new Int32Array(M).fill(-1);
    const stack = new Int32Array(M);
    const least = [];  // per region: its least triangle
    let count = 0;
    for (let seed = 0; seed < M; seed++) {
        if (region[seed] >= 0) continue;
        region[seed] = count;
        let sp = 0, lo = seed;
        stack[sp++] = seed;
        while (sp > 0) {
            const t = stack[--sp];
            if (triangleBefore(tri, t, lo)) lo = t;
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
        least.push(lo);
        count++;
    }
    const byKey = Array.from(least.keys()).sort((a, b) => (
        triangleBefore(tri, least[a], least[b]) ? -1 : triangleBefore(tri, least[b], least[a]) ? 1 : 0));
    const rank = new Int32Array(count);
    for (let r = 0; r < count; r++) rank[byKey[r]] = r;
    for (let t = 0; t < M; t++) region[t] = rank[region[t]];
    return {region, count};
}

/** Is triangle s before triangle t in the canonical order (each rotated to its least vertex)? */
function triangleBefore(tri, s, t) {
    const a0 = tri[3 * s], a1 = tri[3 * s + 1], a2 = tri[3 * s + 2];
    const b0 = tri[3 * t], b1 = tri[3 * t + 1], b2 = tri[3 * t + 2];
    const ra = a0 < a1 ? (a0 < a2 ? 0 : 2) : (a1 < a2 ? 1 : 2);
    const rb = b0 < b1 ? (b0 < b2 ? 0 : 2) : (b1 < b2 ? 1 : 2);
    for (let k = 0; k < 3; k++) {
        const x = tri[3 * s + (ra + k) % 3], y = tri[3 * t + (rb + k) % 3];
        if (x !== y) return x < y;
    }
    return false;
}
