// The paper profile's sections (docs/format.md section 6): raw coordinates,
// a plain bitmap and seed points, each zlib-compressed (inflated by the caller).

import {require} from './errors.js';

export function decodeNodesPaper(raw, n, nOriginal) {
    require('NODE', raw.length === 8 * n, `${raw.length} bytes for ${n} nodes`);
    const v = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    const X = new Float64Array(n), Y = new Float64Array(n), steiner = new Uint8Array(n);
    for (let k = 0; k < n; k++) {
        X[k] = v.getUint32(8 * k, true);
        Y[k] = v.getUint32(8 * k + 4, true);
        steiner[k] = k >= nOriginal ? 1 : 0;
    }
    return {X, Y, steiner};
}

export function decodeEdgeBitsPaper(raw, E) {
    require('EDGE', raw.length === Math.ceil(E / 8), 'bitmap length differs from the edges');
    const bits = new Uint8Array(E);
    for (let e = 0; e < E; e++) bits[e] = (raw[e >> 3] >> (7 - (e & 7))) & 1;
    for (let e = E; e < 8 * raw.length; e++) {
        require('EDGE', ((raw[e >> 3] >> (7 - (e & 7))) & 1) === 0, 'nonzero padding bits');
    }
    return bits;
}

export function decodeFacesPaper(raw, X, Y, tri, region, nRegions) {
    const SEED = 20; // i64 sx, i64 sy, i32 feature
    require('FACE', raw.length % SEED === 0, 'truncated seed list');
    const v = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    const M = tri.length / 3;
    const S = raw.length / SEED;
    const sx = new Array(S), sy = new Array(S), f = new Int32Array(S), at = new Int32Array(S).fill(-1);
    // Seeds are vertex sums of a triangle: found in one pass, keyed by the x sum (an exact
    // number below 2^32).
    const byX = new Map();
    for (let s = 0; s < S; s++) {
        sx[s] = v.getBigInt64(SEED * s, true);
        sy[s] = v.getBigInt64(SEED * s + 8, true);
        f[s] = v.getInt32(SEED * s + 16, true);
        if (sx[s] >= 0n && sx[s] < 2n ** 32n && sy[s] >= 0n && sy[s] < 2n ** 32n) {
            const k = Number(sx[s]);
            if (!byX.has(k)) byX.set(k, []);
            byX.get(k).push(s);
        }
    }
    for (let t = 0; t < M && byX.size; t++) {
        const a = tri[3 * t], b = tri[3 * t + 1], c = tri[3 * t + 2];
        const list = byX.get(X[a] + X[b] + X[c]);
        if (list === undefined) continue;
        const ys = Y[a] + Y[b] + Y[c];
        for (const s of list) if (at[s] < 0 && Number(sy[s]) === ys) at[s] = t;
    }
    const rfeat = new Int32Array(nRegions).fill(-1);
    for (let s = 0; s < S; s++) {
        // Section 6.3: every seed is the vertex sum of one triangle of its face.
        require('FACE', at[s] >= 0, `seed ${s} (${sx[s]}, ${sy[s]}) is not the vertex sum of a triangle`);
        const t = at[s];
        const r = region[t];
        require('FACE', rfeat[r] === -1 || rfeat[r] === f[s], `two seeds in one face (${rfeat[r]} and ${f[s]})`);
        require('FACE', f[s] >= 0, 'negative feature index in a seed');
        rfeat[r] = f[s];
    }
    return rfeat;
}

