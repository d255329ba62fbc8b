// Shared test helpers: a container packer (to craft streams that are valid
// containers but inconsistent), and an exact triangulation checker.
import {crc32, SECTIONS, MAGIC} from '../src/container.js';
import {orientBig} from '../src/predicates.js';

/** A HEAD payload (docs/format.md section 2) from a header object; `profile` may be a raw
 * byte (to craft unknown profiles). */
export function writeHeader(h) {
    const out = [];
    const varint = (v) => {
        do {
            let b = v % 128;
            v = Math.floor(v / 128);
            if (v > 0) b |= 0x80;
            out.push(b);
        } while (v > 0);
    };
    out.push(typeof h.profile === 'number' ? h.profile : ['compact', 'paper'].indexOf(h.profile));
    const f = new DataView(new ArrayBuffer(32));
    [...h.grid.origin, ...h.grid.scale].forEach((v, k) => f.setFloat64(8 * k, v, true));
    out.push(...new Uint8Array(f.buffer));
    const crs = h.grid.crs === null ? null : new TextEncoder().encode(h.grid.crs);
    varint(crs === null ? 0 : crs.length + 1);
    if (crs) out.push(...crs);
    for (const k of ['nodes', 'original', 'triangles', 'edges', 'map_edges', 'constraints',
        'regions', 'features']) varint(h.counts[k]);
    return new Uint8Array(out);
}

/** Sections of a stream (copies), for repacking. */
export function split(bytes) {
    const v = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    let pos = 12;
    const out = {};
    for (const tag of SECTIONS) {
        const len = v.getUint32(pos + 4, true);
        out[tag] = bytes.slice(pos + 8, pos + 8 + len);
        pos += 12 + len;
    }
    return out;
}

/** A container with correct framing and checksums around the given payloads. */
export function pack(sections, major = 2, minor = 4) {
    const parts = [MAGIC, new Uint8Array(new Uint16Array([major, minor]).buffer)];
    const total = () => {
        const n = parts.reduce((a, p) => a + p.length, 0);
        const b = new Uint8Array(n);
        let o = 0;
        for (const p of parts) { b.set(p, o); o += p.length; }
        return b;
    };
    for (const tag of SECTIONS) {
        let payload = sections[tag];
        if (tag === 'END ') payload = new Uint8Array(new Uint32Array([crc32(total())]).buffer);
        const t = new TextEncoder().encode(tag);
        const head = new Uint8Array(8);
        head.set(t);
        new DataView(head.buffer).setUint32(4, payload.length, true);
        const crc = new Uint8Array(4);
        new DataView(crc.buffer).setUint32(0, crc32(payload, crc32(t)), true);
        parts.push(head, payload, crc);
    }
    return total();
}

export async function deflate(bytes) {
    const s = new Blob([bytes]).stream().pipeThrough(new CompressionStream('deflate'));
    return new Uint8Array(await new Response(s).arrayBuffer());
}

/** Convex hull successor map keeping collinear boundary points (monotone chain). */
function hullSuccessor(X, Y) {
    const n = X.length;
    const idx = Array.from({length: n}, (_, i) => i).sort((a, b) => X[a] - X[b] || Y[a] - Y[b]);
    const h = [];
    const chain = (list) => {
        const base = h.length;
        for (const p of list) {
            while (h.length >= base + 2 &&
                orientBig(X[h[h.length - 2]], Y[h[h.length - 2]], X[h[h.length - 1]], Y[h[h.length - 1]],
                    X[p], Y[p]) < 0n) h.pop();
            h.push(p);
        }
        h.pop();
    };
    chain(idx);
    chain(idx.slice().reverse());
    const succ = new Map();
    for (let j = 0; j < h.length; j++) succ.set(h[j], h[(j + 1) % h.length]);
    return succ;
}

/**
 * Throws unless `tri` is a triangulation of the convex hull of the points
 * using every point, with every triangle strictly counter-clockwise and every
 * interior edge locally Delaunay under `isInside(a, b, c, d)` (exact).
 */
export function checkCanonical(X, Y, tri, isInside) {
    const n = X.length, M = tri.length / 3;
    const he = new Map();
    const used = new Uint8Array(n);
    let area = 0n;
    for (let t = 0; t < M; t++) {
        const [a, b, c] = [tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]];
        const o = orientBig(X[a], Y[a], X[b], Y[b], X[c], Y[c]);
        if (o <= 0n) throw new Error(`triangle ${t} (${a}, ${b}, ${c}) is not counter-clockwise`);
        area += o;
        for (const [p, q, r] of [[a, b, c], [b, c, a], [c, a, b]]) {
            const k = `${p},${q}`;
            if (he.has(k)) throw new Error(`half-edge ${k} appears twice`);
            he.set(k, r);
            used[p] = 1;
        }
    }
    for (let v = 0; v < n; v++) if (!used[v]) throw new Error(`point ${v} is not a vertex`);
    const succ = hullSuccessor(X, Y);
    let hullArea = 0n;
    for (const [a, b] of succ) hullArea += BigInt(X[a]) * BigInt(Y[b]) - BigInt(X[b]) * BigInt(Y[a]);
    if (area !== hullArea) throw new Error(`triangles cover ${area}/2, the hull is ${hullArea}/2`);
    for (const [k, r] of he) {
        const [p, q] = k.split(',').map(Number);
        const d = he.get(`${q},${p}`);
        if (d === undefined) {
            if (succ.get(p) !== q) throw new Error(`boundary edge ${k} is not a hull edge`);
            continue;
        }
        if (isInside(p, q, r, d)) throw new Error(`edge ${k} is not locally Delaunay`);
    }
    if (M !== 2 * n - succ.size - 2) throw new Error(`${M} triangles, expected ${2 * n - succ.size - 2}`);
}
