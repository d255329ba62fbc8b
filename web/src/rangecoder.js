// The adaptive binary range decoder of the compact profile (docs/format.md
// section 5.0) and the integer binarisations built on it.  All state is kept
// as unsigned 32-bit values in plain numbers (`>>> 0` after every shift).
//
// Bit models are slots of a Uint32Array: P(bit = 0) in units of 2^-16 in the
// low 16 bits, the model's count above them.  A "prefix model" is 33 slots, a
// "suffix table" 33 x 32 slots (S[k][j] at 32k + j), an "integer model" a
// prefix model followed by its own suffix table, a "sign model" 2 slots (zero
// flag, sign).

import {StreamError} from './errors.js';

const PROB_BITS = 16;
const PROB_ONE = 1 << PROB_BITS;
const TOP = 1 << 24;
// 1 / (2 count + 3): floor(x / d) = floor((x + 0.5) / d) for integers x < 2^18, d < 128, and
// (x + 0.5) * (1 / d) lands at least 1/256 away from an integer, far beyond its rounding.
const INV = Float64Array.from({length: 63}, (_, c) => 1 / (2 * c + 3));
const POW2 = Float64Array.from({length: 31}, (_, k) => 2 ** k);

/** Slots of one prefix model, one suffix table, one integer model, one sign model. */
export const PREFIX_SLOTS = 33;
export const SUFFIX_SLOTS = 33 * 32;
export const UINT_SLOTS = PREFIX_SLOTS + SUFFIX_SLOTS;
export const SIGN_SLOTS = 2;

/** A block of `n` fresh bit models. */
export function models(n) {
    return new Uint32Array(n).fill(PROB_ONE / 2);
}

export class RangeDecoder {
    /**
     * @param {Uint8Array} data  the payload
     * @param {string} section   named in errors
     */
    constructor(data, section) {
        this.section = section;
        if (data.length < 5 || data[0] !== 0) {
            throw new StreamError(section, 'entropy-coded payload is too short or has a bad first byte');
        }
        this.data = data;
        this.pos = 0;
        this.range = 0xffffffff;
        this.code = 0;
        this.cls = 0; // the size class of the last integer `decisions` read by class
        for (let i = 0; i < 5; i++) this.code = ((this.code << 8) | this.nextByte()) >>> 0;
    }

    nextByte() {
        // Reading past the payload yields zeros; `finish` rejects an overrun.
        const b = this.pos < this.data.length ? this.data[this.pos] : 0;
        this.pos++;
        return b;
    }

    /** Decode one bit with the model in slot `i` of `m`. */
    bit(m, i) {
        const v = m[i], p = v & 0xffff, count = v >>> 16;
        const range = this.range, bound = (range >>> PROB_BITS) * p; // < 2^32, exact
        // The adaptation divisor min(2 count + 3, 128) is 128 (a shift) once count reaches 63.
        let bit;
        if (this.code < bound) {
            this.range = bound;
            m[i] = count < 63 ? p + (((PROB_ONE - p) * 2 + 0.5) * INV[count] | 0) + (count + 1) * PROB_ONE
                : p + ((PROB_ONE - p) >>> 6) + 63 * PROB_ONE;
            bit = 0;
        } else {
            this.code -= bound;
            this.range = range - bound;
            m[i] = count < 63 ? p - ((2 * p + 0.5) * INV[count] | 0) + (count + 1) * PROB_ONE
                : p - (p >>> 6) + 63 * PROB_ONE;
            bit = 1;
        }
        if (this.range < TOP) this.renormalize();
        return bit;
    }

    renormalize() {
        const data = this.data;
        do {
            const b = this.pos < data.length ? data[this.pos] : 0; // past the end: zeros
            this.pos++;
            this.range = (this.range << 8) >>> 0;
            this.code = ((this.code << 8) | b) >>> 0;
        } while (this.range < TOP);
    }

    /** Unsigned integer with the prefix model at slot `po` of `pm` and the suffix table at
     * slot `so` of `sm`: unary bit length k, then k bits below the leading one. */
    uintWith(pm, po, sm, so) {
        return this.decisions(false, pm, po, sm, so, null, 0);
    }

    /**
     * The adaptive decisions of one integer, with the coder's state in locals (the hot loop of
     * every section): the same decisions as `bit`, the next model chosen by what they gave.
     * Elias-gamma (`classes` false): the unary length k with the prefix models at `m[o + k]`,
     * then the k bits below the leading one with `s[so + 32k + j]`; returns w - 1.  By size
     * class (true): the 5-level tree at `m[o + node]`, then for a class c >= 1 the sign at
     * `z[zo]` and for c >= 2 the bit below the leading one at `s[so + c]`; returns that much of
     * the value (0, ±1, ±2 or ±3), its class in `this.cls`.
     */
    decisions(classes, m0, o, s, so, z, zo) {
        const data = this.data, end = data.length;
        let range = this.range, code = this.code, pos = this.pos;
        let m = m0, i = o + (classes ? 1 : 0), k = 0, j = -1, w = 1, node = 1, neg = 0;
        for (;;) {
            // Branch-free: the bits of a suffix are close to random, a branch on them mispredicts.
            const v = m[i], p = v & 0xffff, count = v >>> 16;
            const bound = (range >>> PROB_BITS) * p;
            const bit = +(code >= bound);
            range = bound + bit * (range - 2 * bound);
            code -= bit * bound;
            const up = count < 63 ? ((PROB_ONE - p) * 2 + 0.5) * INV[count] | 0 : (PROB_ONE - p) >>> 6;
            const down = count < 63 ? (2 * p + 0.5) * INV[count] | 0 : p >>> 6;
            m[i] = p + up - bit * (up + down) + (count < 63 ? count + 1 : 63) * PROB_ONE;
            while (range < TOP) {
                range = range * 256;
                code = code * 256 + (pos < end ? data[pos] : 0); // past the end: zeros
                pos++;
            }
            if (classes) {
                if (node < 32) { // the class tree
                    node = 2 * node + bit;
                    if (node < 32) {
                        i = o + node;
                        continue;
                    }
                    k = node - 32;
                    if (k === 0) { w = 0; break; }
                    if (k > 30) throw new StreamError(this.section, 'corrupt integer class 31');
                    m = z;
                    i = zo;
                } else if (j < 0) { // the sign
                    neg = bit;
                    if (k === 1) break;
                    m = s;
                    i = so + k;
                    j = 0;
                } else {
                    w = 2 + bit;
                    break;
                }
            } else if (j < 0) {
                if (bit) {
                    if (++k > 32) throw new StreamError(this.section, 'corrupt integer prefix');
                    i++;
                    continue;
                }
                if (k === 0) break;
                m = s;
                i = so + 32 * k;
                j = 0;
            } else {
                w = 2 * w + bit; // up to 2^33 - 1: exact in a double
                i++;
                if (++j === k) break;
            }
        }
        this.range = range;
        this.code = code;
        this.pos = pos;
        if (!classes) return w - 1;
        this.cls = k;
        return neg ? -w : w;
    }

    /** `n <= 16` direct bits (section 5.0): the range split into 2^n equal parts, one taken;
     * a part beyond them (only in a corrupt payload) is rejected. */
    direct(n) {
        const r = Math.floor(this.range / (1 << n)); // range >>> n, for n up to 16
        const v = Math.floor(this.code / r);
        if (v >= 1 << n) throw new StreamError(this.section, 'corrupt direct bits');
        this.code -= v * r;
        this.range = r;
        if (r < TOP) this.renormalize();
        return v;
    }

    /** `n <= 30` direct bits: the high `n - 16` first when there are more than 16. */
    directBits(n) {
        if (n <= 16) return n > 0 ? this.direct(n) : 0;
        const hi = this.direct(n - 16);
        return hi * 65536 + this.direct(16);
    }

    /** Signed integer by size class (section 5.1, version 2.4): the class by the 5-level tree at
     * slots `to + 1 … to + 31` of `tm`, the sign with slot `zo` of `zm`, the bit below the leading
     * one with slot `c` of `top`, the rest direct bits. */
    classSint(zm, zo, tm, to, top) {
        const v = this.decisions(true, tm, to, top, 0, zm, zo), c = this.cls;
        if (c <= 2) return v;
        const a = Math.abs(v) * POW2[c - 2] + this.directBits(c - 2);
        return v < 0 ? -a : a;
    }

    /** Unsigned integer with the integer model starting at slot `o` of `m`. */
    uint(m, o) {
        return this.uintWith(m, o, m, o + PREFIX_SLOTS);
    }

    /** Signed integer: sign model at slot `zo` of `zm`, then the magnitude as `uintWith`. */
    sintWith(zm, zo, pm, po, sm, so) {
        if (this.bit(zm, zo) === 0) return 0;
        const neg = this.bit(zm, zo + 1);
        const v = this.uintWith(pm, po, sm, so) + 1;
        return neg ? -v : v;
    }

    /** Rejects the payload when the decoder read past its end. */
    finish(what) {
        if (this.pos > this.data.length) throw new StreamError(this.section, `${what}: payload ends early`);
    }
}
