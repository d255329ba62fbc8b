// The adaptive binary range decoder of the compact profile (docs/format.md
// section 5.0) and the integer binarisations built on it.  All state is kept
// as unsigned 32-bit values in plain numbers (`>>> 0` after every shift).
//
// Bit models are slots of a Uint16Array holding P(bit = 0) in units of 2^-12;
// an "integer model" is a block of 33 prefix slots followed by 33 x 32 suffix
// slots (suffix[k][j] at 33 + 32k + j), a "signed model" is zero, sign, then
// an integer model.

import {StreamError} from './errors.js';

const PROB_BITS = 12;
const PROB_INIT = 1 << (PROB_BITS - 1);
const ADAPT_SHIFT = 5;
const TOP = 1 << 24;

/** Slots of one integer model. */
export const UINT_SLOTS = 33 + 33 * 32;
/** Slots of one signed model. */
export const SINT_SLOTS = 2 + UINT_SLOTS;

/** A block of `n` fresh bit models. */
export function models(n) {
    return new Uint16Array(n).fill(PROB_INIT);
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
        const p = m[i];
        const bound = (this.range >>> PROB_BITS) * p; // < 2^32, exact
        let bit;
        if (this.code < bound) {
            this.range = bound;
            m[i] = p + (((1 << PROB_BITS) - p) >> ADAPT_SHIFT);
            bit = 0;
        } else {
            this.code -= bound;
            this.range -= bound;
            m[i] = p - (p >> ADAPT_SHIFT);
            bit = 1;
        }
        while (this.range < TOP) {
            this.range = (this.range << 8) >>> 0;
            this.code = ((this.code << 8) | this.nextByte()) >>> 0;
        }
        return bit;
    }

    /** Unsigned integer with the integer model starting at slot `o` of `m`. */
    uint(m, o) {
        let k = 0;
        while (this.bit(m, o + k) === 1) {
            if (++k > 32) throw new StreamError(this.section, 'corrupt integer prefix');
        }
        let w = 1; // up to 2^33 - 1: exact in a double
        const s = o + 33 + 32 * k;
        for (let j = 0; j < k; j++) w = 2 * w + this.bit(m, s + j);
        return w - 1;
    }

    /** Signed integer with the signed model starting at slot `o` of `m`. */
    sint(m, o) {
        if (this.bit(m, o) === 0) return 0;
        const neg = this.bit(m, o + 1);
        const v = this.uint(m, o + 2) + 1;
        return neg ? -v : v;
    }

    /** Rejects the payload when the decoder read past its end. */
    finish(what) {
        if (this.pos > this.data.length) throw new StreamError(this.section, `${what}: payload ends early`);
    }
}
