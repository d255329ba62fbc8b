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
const MAX_DIVISOR = 128;
const TOP = 1 << 24;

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
        const bound = (this.range >>> PROB_BITS) * p; // < 2^32, exact
        let bit;
        if (this.code < bound) {
            this.range = bound;
            bit = 0;
        } else {
            this.code -= bound;
            this.range -= bound;
            bit = 1;
        }
        const d = Math.min(2 * count + 3, MAX_DIVISOR);
        const q = bit ? p - Math.floor(2 * p / d) : p + Math.floor(2 * (PROB_ONE - p) / d);
        m[i] = q + (count < 63 ? count + 1 : 63) * PROB_ONE;
        while (this.range < TOP) {
            this.range = (this.range << 8) >>> 0;
            this.code = ((this.code << 8) | this.nextByte()) >>> 0;
        }
        return bit;
    }

    /** Unsigned integer with the prefix model at slot `po` of `pm` and the suffix table at
     * slot `so` of `sm`. */
    uintWith(pm, po, sm, so) {
        let k = 0;
        while (this.bit(pm, po + k) === 1) {
            if (++k > 32) throw new StreamError(this.section, 'corrupt integer prefix');
        }
        let w = 1; // up to 2^33 - 1: exact in a double
        const s = so + 32 * k;
        for (let j = 0; j < k; j++) w = 2 * w + this.bit(sm, s + j);
        return w - 1;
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
