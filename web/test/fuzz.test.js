// A fuzz target for the browser decoder: sections of the fixture streams mutated behind valid
// checksums (counts in HEAD, bytes overwritten, cut or inserted); every mutant must decode or
// be rejected with a StreamError naming its section, never another error (RangeError,
// TypeError) and never a hang.  PMCDT_FUZZ_ITERS mutants (default 200); more on demand.
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {decode, StreamError, parseHeader} from '../pmcdt.js';
import {fixtures} from '../testlib/fixtures.js';
import {split, pack, writeHeader} from '../testlib/helpers.js';

const fx = fixtures();
const ITERS = Number(process.env.PMCDT_FUZZ_ITERS || 200);
const COUNTS = ['nodes', 'original', 'triangles', 'edges', 'map_edges', 'constraints', 'regions', 'features'];
const INTERESTING = [0, 1, 2, 255, 256, 2 ** 16, 2 ** 24, 2 ** 27, 2 ** 31, 2 ** 32, 2 ** 40 - 1];
const TAGS = ['HEAD', 'NODE', 'EDGE', 'CONS', 'FACE', 'ATTR'];

function mulberry32(seed) {
    return () => {
        seed = (seed + 0x6d2b79f5) | 0;
        let t = Math.imul(seed ^ (seed >>> 15), 1 | seed);
        t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
        return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
}

function mutant(bytes, rand) {
    const s = split(bytes);
    const int = (n) => Math.floor(rand() * n);
    const h = parseHeader(s.HEAD);
    for (let k = 1 + int(3); k > 0; k--) {
        const tag = TAGS[int(TAGS.length)], p = s[tag], op = int(4);
        if (op === 0) {
            h.counts[COUNTS[int(COUNTS.length)]] = INTERESTING[int(INTERESTING.length)] + int(3) - (int(2) ? 1 : 0);
            for (const c of COUNTS) h.counts[c] = Math.max(0, Math.min(h.counts[c], 2 ** 40 - 1));
            s.HEAD = writeHeader(h);
        } else if (op === 1 && p.length) {
            const q = p.slice();
            for (let j = 1 + int(4); j > 0; j--) q[int(q.length)] = int(256);
            s[tag] = q;
        } else if (op === 2) {
            s[tag] = p.slice(0, int(p.length + 1));
        } else {
            const at = int(p.length + 1), extra = Uint8Array.from({length: 1 + int(8)}, () => int(256));
            s[tag] = new Uint8Array([...p.subarray(0, at), ...extra, ...p.subarray(at)]);
        }
    }
    return pack(s);
}

test('fuzzed streams decode or throw a StreamError naming the section', {skip: fx.skip}, async () => {
    const bases = ['compact', 'paper', 'conformed', 'hybrid'].map((n) => fx.read(`${n}.pmcdt`));
    const rand = mulberry32(Number(process.env.PMCDT_FUZZ_SEED || 1));
    let rejected = 0;
    for (let i = 0; i < ITERS; i++) {
        const bytes = mutant(bases[i % bases.length], rand);
        try {
            await decode(bytes, {maxInflated: 2 ** 22});
        } catch (e) {
            assert.ok(e instanceof StreamError, `mutant ${i}: ${e && e.stack}`);
            assert.ok(e.section && e.message.startsWith(`pmcdt stream, section ${e.section}: `), e.message);
            rejected++;
        }
    }
    assert.ok(rejected > ITERS / 2, `only ${rejected} of ${ITERS} mutants rejected`);
});
