import {test} from 'node:test';
import assert from 'node:assert/strict';
import {RangeDecoder, models, UINT_SLOTS, PREFIX_SLOTS, SUFFIX_SLOTS} from '../src/rangecoder.js';
import {decodeNodesCompact, decodeEdgeBitsCompact, decodeFacesCompact, decodeConstraintsCompact}
    from '../src/compact.js';
import {StreamError} from '../src/errors.js';
import {fixtures, hexBytes} from '../testlib/fixtures.js';

const fx = fixtures();

// The matching encoder of docs/format.md 5.0 (64-bit low as an exact double:
// it never exceeds 2^33), written here to test the decoder independently.
class RangeEncoder {
    constructor() { this.low = 0; this.range = 0xffffffff; this.cache = 0; this.pending = 1; this.out = []; }
    bit(m, i, bit) {
        const p = m[i] & 0xffff, n = m[i] >>> 16, bound = (this.range >>> 16) * p;
        if (bit === 0) this.range = bound;
        else { this.low += bound; this.range -= bound; }
        const d = Math.min(2 * n + 3, 128);
        m[i] = (bit ? p - Math.floor(2 * p / d) : p + Math.floor(2 * (65536 - p) / d)) + Math.min(n + 1, 63) * 65536;
        while (this.range < 2 ** 24) { this.range = (this.range << 8) >>> 0; this.shift(); }
    }
    shift() {
        if (this.low < 0xff000000 || this.low >= 2 ** 32) {
            const carry = this.low >= 2 ** 32 ? 1 : 0;
            let byte = this.cache;
            do { this.out.push((byte + carry) & 0xff); byte = 0xff; } while (--this.pending !== 0);
            this.cache = Math.floor(this.low / 2 ** 24) & 0xff;
        }
        this.pending++;
        this.low = (this.low % 2 ** 24) * 256;
    }
    uintWith(pm, po, sm, so, v) {
        const w = v + 1;
        let k = 0;
        while (2 ** (k + 1) <= w) k++;
        for (let i = 0; i < k; i++) this.bit(pm, po + i, 1);
        this.bit(pm, po + k, 0);
        for (let j = 0; j < k; j++) this.bit(sm, so + 32 * k + j, Math.floor(w / 2 ** (k - 1 - j)) & 1);
    }
    uint(m, o, v) { this.uintWith(m, o, m, o + 33, v); }
    // A signed integer whose prefix model and suffix table live apart (as in NODE).
    sint(zm, pm, sm, v) {
        this.bit(zm, 0, v !== 0 ? 1 : 0);
        if (v === 0) return;
        this.bit(zm, 1, v < 0 ? 1 : 0);
        this.uintWith(pm, 0, sm, 0, Math.abs(v) - 1);
    }
    finish() { for (let i = 0; i < 5; i++) this.shift(); return Uint8Array.from(this.out); }
}

function lcg(seed) {
    let s = seed >>> 0;
    return () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32);
}

test('the range decoder inverts the specified encoder (skewed bits, integers)', () => {
    for (const seed of [1, 2, 3]) {
        const rnd = lcg(seed);
        const ops = [];
        for (let i = 0; i < 5000; i++) {
            const r = rnd();
            if (r < 0.6) ops.push(['bit', Math.floor(rnd() * 4), rnd() < 0.05 * (1 + (i % 4)) ? 1 : 0]);
            else if (r < 0.8) ops.push(['uint', 0, Math.floor(rnd() ** 4 * 2 ** (rnd() < 0.02 ? 33 : 20))]);
            else ops.push(['sint', 0, Math.round((rnd() - 0.5) * 2 ** (1 + Math.floor(rnd() * 31))) || 0]);
        }
        const fresh = () => [models(4), models(UINT_SLOTS), models(2), models(PREFIX_SLOTS), models(SUFFIX_SLOTS)];
        const enc = new RangeEncoder();
        let [mb, mu, mz, mp, msf] = fresh();
        for (const [op, slot, v] of ops) {
            if (op === 'bit') enc.bit(mb, slot, v);
            else if (op === 'uint') enc.uint(mu, 0, v);
            else enc.sint(mz, mp, msf, v);
        }
        const bytes = enc.finish();
        assert.equal(bytes[0], 0);
        const dec = new RangeDecoder(bytes, 'TEST');
        [mb, mu, mz, mp, msf] = fresh();
        for (const [op, slot, v] of ops) {
            const got = op === 'bit' ? dec.bit(mb, slot) : op === 'uint' ? dec.uint(mu, 0)
                : dec.sintWith(mz, 0, mp, 0, msf, 0);
            assert.equal(got, v);
        }
        dec.finish('test');
        // Cutting the flush short makes the decoder read past the end.
        const cut = new RangeDecoder(bytes.subarray(0, bytes.length - 3), 'TEST');
        [mb, mu, mz, mp, msf] = fresh();
        for (const [op, slot] of ops) {
            if (op === 'bit') cut.bit(mb, slot); else if (op === 'uint') cut.uint(mu, 0);
            else cut.sintWith(mz, 0, mp, 0, msf, 0);
        }
        assert.throws(() => cut.finish('test'), StreamError);
    }
});

test('a payload must start with a zero byte and hold five bytes', () => {
    assert.throws(() => new RangeDecoder(Uint8Array.of(1, 0, 0, 0, 0), 'NODE'), /section NODE: .*first byte/);
    assert.throws(() => new RangeDecoder(Uint8Array.of(0, 0, 0, 0), 'EDGE'), /section EDGE/);
});

test('an integer prefix longer than 32 is rejected', () => {
    const enc = new RangeEncoder();
    const m = models(UINT_SLOTS);
    for (let i = 0; i < 40; i++) enc.bit(m, Math.min(i, 32), 1);
    const dec = new RangeDecoder(enc.finish(), 'FACE');
    assert.throws(() => dec.uint(models(UINT_SLOTS), 0), /corrupt integer prefix/);
});

test('payloads of the compiled core decode to their values', {skip: fx.skip}, () => {
    const p = fx.json('payloads.json');
    const nodes = decodeNodesCompact(hexBytes(p.nodes.hex), p.nodes.xy.length);
    assert.deepEqual(Array.from(nodes.X), p.nodes.xy.map((q) => q[0]));
    assert.deepEqual(Array.from(nodes.Y), p.nodes.xy.map((q) => q[1]));
    assert.deepEqual(Array.from(nodes.steiner), p.nodes.steiner);
    for (const [name, minor] of [['nodes_v2_2', 2], ['nodes_v2_2', 3], ['nodes', 4], ['nodes_grid', 4]]) {
        const want = p[name].xy ?? p.nodes.xy, got = decodeNodesCompact(hexBytes(p[name].hex), want.length, minor);
        assert.deepEqual(Array.from(got.X), want.map((q) => q[0]), name);
        assert.deepEqual(Array.from(got.Y), want.map((q) => q[1]), name);
    }
    assert.equal(hexBytes(p.nodes.hex)[1] >> 7, 0); // 2.4's mode: by size class
    assert.equal(hexBytes(p.nodes_grid.hex)[1] >> 7, 1); // Elias-gamma, for the repeated steps
    assert.throws(() => decodeNodesCompact(hexBytes(p.nodes_class_31.hex), 2, 4),
        (e) => e instanceof StreamError && e.section === 'NODE' && /class 31/.test(e.message));
    const edges = Int32Array.from(p.edges.edges.flat());
    const bits = decodeEdgeBitsCompact(hexBytes(p.edges.hex), edges, Uint8Array.from(p.edges.steiner), 200,
        Uint8Array.from(p.edges.known));
    assert.deepEqual(Array.from(bits), p.edges.bits);
    const c = p.constraints;
    const pairs = decodeConstraintsCompact(hexBytes(c.hex), c.pairs.length, Int32Array.from(c.tri.flat()),
        Int32Array.from(c.opp), c.n);
    assert.deepEqual(Array.from(pairs), c.pairs.flat());
    assert.ok(c.pairs.some(([a, b]) => b !== a + 1) && c.pairs.some(([a, b]) => b === a + 1));
    assert.deepEqual(Array.from(decodeFacesCompact(hexBytes(p.faces.hex), p.faces.features.length)),
        p.faces.features);
    // One region too many reads past the end of the payload.
    assert.throws(() => decodeFacesCompact(hexBytes(p.faces.hex), p.faces.features.length + 50),
        /section FACE/);
});

test('direct bits beyond the parts of the range are rejected', () => {
    // code = range = 2^32 - 1 (no encoder leaves code >= range): one direct bit reads part 2.
    const dec = new RangeDecoder(Uint8Array.of(0, 255, 255, 255, 255), 'NODE');
    assert.throws(() => dec.direct(1), (e) => e instanceof StreamError && /corrupt direct bits/.test(e.message));
    const ok = new RangeDecoder(Uint8Array.of(0, 128, 0, 0, 0), 'NODE');
    assert.equal(ok.directBits(20), 0x80000);
});
