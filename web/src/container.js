// The .pmcdt container (docs/format.md section 1): magic, version, then the
// checksummed sections HEAD NODE EDGE CONS FACE ATTR END, each exactly once,
// in that order, nothing after END.

import {StreamError, require} from './errors.js';
import {Inflate} from '../vendor/fflate/browser.js';

export const MAGIC = Uint8Array.of(0x89, 0x50, 0x4d, 0x43, 0x0d, 0x0a, 0x1a, 0x0a);
export const VERSION_MAJOR = 2;
export const SECTIONS = ['HEAD', 'NODE', 'EDGE', 'CONS', 'FACE', 'ATTR', 'END '];

// Varints (section 2) are below 2^40: at most 6 bytes, never over-long.
const VARINT_LIMIT = 2 ** 40, VARINT_BYTES = 6;
// A deflate stream of L bytes inflates to at most 1032 L bytes (a 258-byte match takes at
// least two bits): a larger declared size is a lie, rejected before inflating.
export const DEFLATE_RATIO = 1032;
// What this decoder inflates per section unless told otherwise (its own resource limit,
// not a rule of the format): the `maxInflated` option of decode().
export const MAX_INFLATED = 2 ** 28;

// CRC-32/ISO-HDLC (zlib's crc32): reflected polynomial 0xEDB88320.
const CRC_TABLE = (() => {
    const t = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
        let c = n;
        for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
        t[n] = c >>> 0;
    }
    return t;
})();

/**
 * CRC-32 of `bytes`, continuing from `crc` (0 to start), as zlib.crc32.
 * @param {Uint8Array} bytes
 * @param {number} [crc]
 * @returns {number} unsigned 32-bit
 */
export function crc32(bytes, crc = 0) {
    let c = ~crc >>> 0;
    for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
    return ~c >>> 0;
}

function tagAt(bytes, pos) {
    return String.fromCharCode(bytes[pos], bytes[pos + 1], bytes[pos + 2], bytes[pos + 3]);
}

/**
 * Split a stream into its section payloads, checking magic, version, tag
 * order, lengths, the CRC of every section and the whole-stream CRC in END.
 * @param {Uint8Array} bytes
 * @returns {Record<string, Uint8Array>} payload per tag (views into `bytes`)
 */
export function unpack(bytes) {
    const n = bytes.length;
    if (n < MAGIC.length + 4) {
        throw new StreamError('container', `${n} bytes is too short for a pmcdt stream`);
    }
    for (let i = 0; i < MAGIC.length; i++) {
        require('container', bytes[i] === MAGIC[i], 'not a pmcdt stream (bad magic bytes)');
    }
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const major = view.getUint16(8, true), minor = view.getUint16(10, true);
    require('container', major === VERSION_MAJOR,
        `format version ${major}.${minor} is not supported (this decoder reads ${VERSION_MAJOR}.x)`);
    let pos = MAGIC.length + 4;
    const sections = {};
    let whole = 0;
    for (const tag of SECTIONS) {
        if (tag === 'END ') whole = crc32(bytes.subarray(0, pos));
        if (pos + 8 > n) throw new StreamError(tag, `truncated: the stream ends at byte ${n} before it`);
        const found = tagAt(bytes, pos);
        require(tag, found === tag, `expected at byte ${pos}, found tag ${JSON.stringify(found)}`);
        const length = view.getUint32(pos + 4, true);
        const end = pos + 8 + length;
        require(tag, end + 4 <= n, `truncated: declares ${length} bytes, the stream ends first`);
        const crc = view.getUint32(end, true);
        // The CRC covers the tag bytes followed by the payload.
        require(tag, crc === crc32(bytes.subarray(pos + 8, end), crc32(bytes.subarray(pos, pos + 4))),
            'checksum mismatch (corrupt data)');
        sections[tag] = bytes.subarray(pos + 8, end);
        pos = end + 4;
    }
    require('END', pos === n, `${n - pos} unexpected bytes after the end`);
    const endPayload = sections['END '];
    require('END', endPayload.length === 4 &&
        new DataView(endPayload.buffer, endPayload.byteOffset, 4).getUint32(0, true) === whole,
    'whole-stream checksum mismatch (corrupt container)');
    return sections;
}

/** (major, minor) of a stream whose container `unpack` accepted. */
export function version(bytes) {
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    return [view.getUint16(8, true), view.getUint16(10, true)];
}

/**
 * The unsigned LEB128 integer at `pos` (section 2): at most 6 bytes, no over-long
 * encoding (a zero last byte), below 2^40.
 * @returns {[number, number]} the value and the position after it
 */
export function readVarint(bytes, pos, section, what = 'a varint') {
    let v = 0, scale = 1;
    for (let k = 0; k < VARINT_BYTES; k++) {
        if (pos + k >= bytes.length) throw new StreamError(section, `${what} is truncated`);
        const b = bytes[pos + k];
        v += (b & 0x7f) * scale;
        scale *= 128;
        if (!(b & 0x80)) {
            require(section, !(b === 0 && k > 0), `${what} is over-long (a zero last byte)`);
            require(section, v < VARINT_LIMIT, `${what} of ${v} is 2^40 or more`);
            return [v, pos + k + 1];
        }
    }
    throw new StreamError(section, `${what} runs over ${VARINT_BYTES} bytes`);
}

/**
 * zlib (RFC 1950) decompression, synchronous (fflate's inflater), so that the whole decoder
 * can run synchronously where an API needs it (OpenLayers' formats).  The payload must be
 * exactly one complete zlib stream: header, deflate data to its final block, Adler-32 of the
 * output, nothing after.  Nothing beyond the smallest of `size` (the exact size the format
 * knows), `atMost` (the most it allows), `limit` (this decoder's own) and 1032 x the payload
 * is kept: the input goes in by slices, so a zlib bomb stops within a slice's output of it.
 * @param {string} section  named in the error on bad data
 * @param {Uint8Array} payload
 * @param {{size?: number, atMost?: number, limit?: number}} [opts]
 * @returns {Uint8Array}
 */
export function inflate(section, payload, {size, atMost, limit = MAX_INFLATED} = {}) {
    const bad = (why) => new StreamError(section, `bad deflate data (${why})`);
    const n = payload.length;
    if (size !== undefined) {
        require(section, size <= DEFLATE_RATIO * n,
            `${n} deflate bytes cannot inflate to the ${size} bytes declared`);
        require(section, size <= limit,
            `declares ${size} inflated bytes, beyond this decoder's limit of ${limit} (maxInflated)`);
    }
    let allowed = DEFLATE_RATIO * n;
    if (atMost !== undefined) allowed = Math.min(allowed, atMost);
    const cap = size !== undefined ? size : Math.min(allowed, limit);
    if (n < 6) throw bad('shorter than a zlib stream');
    const cmf = payload[0], flg = payload[1];
    if ((cmf & 0x0f) !== 8 || cmf >> 4 > 7 || ((cmf << 8) | flg) % 31 !== 0 || flg & 0x20) {
        throw bad('not a zlib header');
    }
    const parts = [];
    let total = 0;
    const inflater = new Inflate((chunk) => {
        parts.push(chunk);
        total += chunk.length;
    });
    const SLICE = 1 << 14; // at most 16.5 MB of output per slice
    try {
        for (let at = 2; at < n && total <= cap; at += SLICE) {
            inflater.push(payload.subarray(at, Math.min(at + SLICE, n)), at + SLICE >= n);
        }
    } catch (e) {
        throw bad(e && e.message ? e.message : String(e));
    }
    require(section, total <= cap, `inflates to more than ${cap} bytes` +
        (size === undefined && cap < allowed ? ' (this decoder\'s limit, maxInflated)' : ''));
    // fflate 0.8's Inflate keeps the unread input in `p` and the bit offset into its first
    // byte in `s.p`: what is left after the final block must be the 4 bytes of the checksum.
    const rest = inflater.p, bit = inflater.s && inflater.s.p;
    if (!(rest instanceof Uint8Array) || typeof bit !== 'number') throw bad('unknown inflater state');
    const left = rest.length - (bit & 7 ? 1 : 0);
    if (left < 4) throw bad('truncated');
    if (left > 4) throw bad(`${left - 4} bytes after the end of the zlib stream`);
    let out = parts.length === 1 ? parts[0] : new Uint8Array(total);
    if (parts.length !== 1) {
        let at = 0;
        for (const p of parts) {
            out.set(p, at);
            at += p.length;
        }
    }
    if (parts.length === 0) out = new Uint8Array(0);
    const want = ((payload[n - 4] << 24) | (payload[n - 3] << 16) | (payload[n - 2] << 8) | payload[n - 1]) >>> 0;
    if (adler32(out) !== want) throw bad('Adler-32 mismatch');
    if (size !== undefined) {
        require(section, out.length === size, `inflates to ${out.length} bytes, ${size} expected`);
    }
    return out;
}

function adler32(bytes) {
    let a = 1, b = 0;
    for (let i = 0; i < bytes.length;) {
        const end = Math.min(i + 5552, bytes.length); // no overflow before the modulo
        for (; i < end; i++) {
            a += bytes[i];
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    return ((b << 16) | a) >>> 0;
}
