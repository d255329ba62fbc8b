// The HEAD section (docs/format.md section 2): u8 profile, 4 x f64 grid, varint CRS length + 1
// and UTF-8 bytes, 8 varint counts, nothing after; then what every triangulation of N nodes
// satisfies, and what a payload of its length can hold (checked before anything is allocated).

import {StreamError, require} from './errors.js';
import {readVarint, DEFLATE_RATIO} from './container.js';

export const PROFILES = ['compact', 'paper'];
export const COUNT_KEYS = ['nodes', 'original', 'triangles', 'edges', 'map_edges', 'constraints',
    'regions', 'features'];
// A compact payload of L bytes holds at most 2^14 L binary decisions (each narrows the range
// by a factor of at least 1 - 2^-11; L bytes let it shrink by at most 256^(L - 4)).
export const RANGE_DECISIONS = 2 ** 14;
// The most nodes this decoder accepts unless told otherwise (`maxNodes`): its own resource
// limit, not a rule of the format.
export const MAX_NODES = 2 ** 24;

const utf8 = new TextDecoder('utf-8', {fatal: true, ignoreBOM: true}); // a BOM is kept, as in Python
// Control characters a CRS may not hold (tab, line feed and carriage return may: WKT).
const CRS_CONTROL = /[\u0000-\u0008\u000b\u000c\u000e-\u001f\u007f]/;

/** Section 2: the HEAD payload as {profile, grid: {origin, scale, crs}, counts}. */
export function parseHeader(payload) {
    const bytes = payload instanceof Uint8Array ? payload : new Uint8Array(payload);
    require('HEAD', bytes.length >= 33, `not a valid header (truncated at ${bytes.length} bytes)`);
    const p = bytes[0];
    require('HEAD', p < PROFILES.length, `not a valid header (unknown profile ${p})`);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const g = [0, 1, 2, 3].map((k) => view.getFloat64(1 + 8 * k, true));
    checkGrid(g);
    let [nCrs, pos] = readVarint(bytes, 33, 'HEAD', 'the CRS length');
    let crs = null;
    if (nCrs > 0) {
        require('HEAD', pos + nCrs - 1 <= bytes.length, 'the CRS runs past the header');
        try {
            crs = utf8.decode(bytes.subarray(pos, pos + nCrs - 1));
        } catch (e) {
            throw new StreamError('HEAD', `the CRS is not UTF-8 (${e.message})`);
        }
        require('HEAD', !/^[ \t\r\n]*$/.test(crs) && !CRS_CONTROL.test(crs),
            `the CRS ${JSON.stringify(crs.slice(0, 40))} is empty or holds control characters`);
        pos += nCrs - 1;
    }
    const counts = {};
    for (const k of COUNT_KEYS) [counts[k], pos] = readVarint(bytes, pos, 'HEAD', `the count ${k}`);
    require('HEAD', pos === bytes.length, `${bytes.length - pos} bytes after the last field`);
    checkCounts(counts);
    return {profile: PROFILES[p], grid: {origin: [g[0], g[1]], scale: [g[2], g[3]], crs}, counts};
}

function checkGrid([x0, y0, sx, sy]) {
    require('HEAD', [x0, y0, sx, sy].every(Number.isFinite), `the grid ${[x0, y0, sx, sy]} is not finite`);
    require('HEAD', sx !== 0 && sy !== 0, `the grid scale (${sx}, ${sy}) is zero`);
    require('HEAD', Number.isFinite(x0 + sx * (2 ** 30 - 1)) && Number.isFinite(y0 + sy * (2 ** 30 - 1)),
        'grid points overflow the CRS\'s numbers');
}

function checkCounts(c) {
    const n = c.nodes;
    for (const [key, most] of [['original', n], ['triangles', 2 * n], ['edges', 3 * n],
        ['map_edges', c.edges], ['constraints', c.edges], ['regions', c.triangles]]) {
        require('HEAD', c[key] <= most,
            `${key} ${c[key]} exceeds ${most}, impossible with ${n} nodes and ${c.edges} edges`);
    }
}

/** Counts no payload of its length can hold, rejected before anything is allocated. */
export function checkLengths(c, s, profile, maxNodes = MAX_NODES) {
    const n = c.nodes, k = c.constraints;
    if (profile === 'compact') {
        // Every node takes at least three decisions, every constraint one.
        require('NODE', 3 * n <= RANGE_DECISIONS * s.NODE.length,
            `${n} nodes cannot be coded in ${s.NODE.length} bytes`);
        require('CONS', k <= RANGE_DECISIONS * s.CONS.length,
            `${k} constraints cannot be coded in ${s.CONS.length} bytes`);
    } else {
        require('NODE', 8 * n <= DEFLATE_RATIO * s.NODE.length,
            `${n} nodes cannot be coded in ${s.NODE.length} deflate bytes`);
        require('CONS', 8 * k <= DEFLATE_RATIO * s.CONS.length,
            `${k} constraints cannot be coded in ${s.CONS.length} deflate bytes`);
    }
    require('NODE', n <= maxNodes, `${n} nodes, beyond this decoder's limit of ${maxNodes} (maxNodes)`);
}
