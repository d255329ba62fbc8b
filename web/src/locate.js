// Point location in a decoded map: which triangle, and so which feature, holds a point.
// A uniform bucket grid over the triangles' bounding boxes, in grid coordinates; used by the
// viewer's hover and by the adapters' picking.

/** Finds the triangle of a decoded map under a point (grid coordinates). */
export class TriangleIndex {
    /**
     * @param {Int32Array} points     x0, y0, x1, y1, ... (a decoded map's `points`)
     * @param {Int32Array} triangles  3 node ids per counter-clockwise triangle
     */
    constructor(points, triangles) {
        const M = triangles.length / 3, P = points, T = triangles;
        let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
        for (let i = 0; i < P.length; i += 2) {
            if (P[i] < x0) x0 = P[i];
            if (P[i] > x1) x1 = P[i];
            if (P[i + 1] < y0) y0 = P[i + 1];
            if (P[i + 1] > y1) y1 = P[i + 1];
        }
        const side = Math.max(1, Math.ceil(Math.sqrt(M / 2)));
        const cw = Math.max(x1 - x0, 1) / side, ch = Math.max(y1 - y0, 1) / side;
        const cell = (v, c) => Math.min(side - 1, Math.max(0, Math.floor(v / c)));
        const box = new Int32Array(4 * M), count = new Int32Array(side * side + 1);
        for (let t = 0; t < M; t++) {
            const a = 2 * T[3 * t], b = 2 * T[3 * t + 1], c = 2 * T[3 * t + 2];
            const i0 = cell(Math.min(P[a], P[b], P[c]) - x0, cw), i1 = cell(Math.max(P[a], P[b], P[c]) - x0, cw);
            const j0 = cell(Math.min(P[a + 1], P[b + 1], P[c + 1]) - y0, ch);
            const j1 = cell(Math.max(P[a + 1], P[b + 1], P[c + 1]) - y0, ch);
            box[4 * t] = i0; box[4 * t + 1] = j0; box[4 * t + 2] = i1; box[4 * t + 3] = j1;
            for (let j = j0; j <= j1; j++) for (let i = i0; i <= i1; i++) count[j * side + i + 1]++;
        }
        for (let c = 1; c <= side * side; c++) count[c] += count[c - 1];
        const items = new Int32Array(count[side * side]), fill = count.slice(0, side * side);
        for (let t = 0; t < M; t++) {
            for (let j = box[4 * t + 1]; j <= box[4 * t + 3]; j++) {
                for (let i = box[4 * t]; i <= box[4 * t + 2]; i++) items[fill[j * side + i]++] = t;
            }
        }
        Object.assign(this, {P, T, x0, y0, side, cw, ch, start: count, items});
    }

    /**
     * The triangle containing grid point (x, y) (on its border counts), or -1.
     * @param {number} x
     * @param {number} y
     * @returns {number}
     */
    locate(x, y) {
        const {P, T, side, cw, ch, start, items} = this;
        const u = x - this.x0, v = y - this.y0;
        if (!(u >= 0 && v >= 0 && u <= side * cw && v <= side * ch)) return -1;
        // Points on the far border belong to the last row / column.
        const c = Math.min(side - 1, Math.floor(v / ch)) * side + Math.min(side - 1, Math.floor(u / cw));
        for (let s = start[c]; s < start[c + 1]; s++) {
            const t = items[s];
            const a = 2 * T[3 * t], b = 2 * T[3 * t + 1], cc = 2 * T[3 * t + 2];
            const ax = P[a], ay = P[a + 1], bx = P[b], by = P[b + 1], cx = P[cc], cy = P[cc + 1];
            if ((bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0 &&
                (cx - bx) * (y - by) - (cy - by) * (x - bx) >= 0 &&
                (ax - cx) * (y - cy) - (ay - cy) * (x - cx) >= 0) return t;
        }
        return -1;
    }
}
