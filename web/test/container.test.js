import {test} from 'node:test';
import assert from 'node:assert/strict';
import {deflateSync} from 'node:zlib';
import {crc32, unpack, inflate} from '../src/container.js';
import {decode, StreamError} from '../pmcdt.js';
import {fixtures} from '../testlib/fixtures.js';
import {split, pack} from '../testlib/helpers.js';

const fx = fixtures();
const skip = fx.skip;

test('crc32 matches CRC-32/ISO-HDLC check values', () => {
    const enc = new TextEncoder();
    assert.equal(crc32(enc.encode('123456789')), 0xcbf43926);
    assert.equal(crc32(new Uint8Array(0)), 0);
    assert.equal(crc32(enc.encode('The quick brown fox jumps over the lazy dog')), 0x414fa339);
    // Continuation equals one pass over the concatenation.
    const all = enc.encode('HEAD{"profile":"compact"}');
    assert.equal(crc32(all.subarray(4), crc32(all.subarray(0, 4))), crc32(all));
});

test('the container of a reference stream splits into its sections', {skip}, () => {
    const s = unpack(fx.read('small.pmcdt'));
    assert.deepEqual(Object.keys(s), ['HEAD', 'NODE', 'EDGE', 'CONS', 'FACE', 'ATTR', 'END ']);
    assert.equal(s.HEAD[0], 0);  // the compact profile
});

async function rejects(bytes, section, pattern) {
    await assert.rejects(decode(bytes), (e) => {
        assert.ok(e instanceof StreamError, `not a StreamError: ${e}`);
        if (section) assert.equal(e.section, section, e.message);
        if (pattern) assert.match(e.message, pattern);
        return true;
    });
}

test('foreign, future and damaged containers are rejected naming the section', {skip}, async () => {
    const good = fx.read('small.pmcdt');
    await rejects(new TextEncoder().encode('{"type": "FeatureCollection"}'), 'container', /magic/);
    await rejects(good.subarray(0, 5), 'container', /too short/);
    const v3 = good.slice();
    v3[8] = 3;
    v3[10] = 0;
    await rejects(v3, 'container', /version 3\.0 is not supported/);
    await rejects(new Uint8Array([...good, 0]), 'END', /unexpected bytes/);
    // A flipped byte inside a payload is caught by that section's CRC.
    const s = split(good);
    const nodeAt = 12 + 12 + s.HEAD.length + 8;
    const bad = good.slice();
    bad[nodeAt] ^= 0x40;
    await rejects(bad, 'NODE', /checksum/);
    // Sections out of order.
    const swapped = good.slice();
    swapped.set(new TextEncoder().encode('EDGE'), nodeAt - 8);
    await rejects(swapped, 'NODE', /found tag "EDGE"/);
    // A future minor version is read (and then fails only the whole-stream CRC).
    const minor = good.slice();
    minor[10] = 7;
    await rejects(minor, 'END', /whole-stream/);
    const repacked = pack(s, 2, 7);
    assert.equal((await decode(repacked)).triangles.length, (await decode(good)).triangles.length);
});

test('every truncation of a stream is rejected', {skip}, async () => {
    const good = fx.read('small.pmcdt');
    for (let len = 0; len < good.length; len++) await rejects(good.subarray(0, len));
});

test('every single flipped byte is rejected', {skip}, async () => {
    const good = fx.read('small.pmcdt');
    for (let i = 0; i < good.length; i++) {
        const bad = good.slice();
        bad[i] ^= 1 << (i % 8);
        await rejects(bad);
    }
});

test('inflate takes exactly one complete zlib stream', () => {
    const data = new TextEncoder().encode('pmcdt '.repeat(5000));
    for (const level of [0, 1, 9]) {
        assert.deepEqual(inflate('ATTR', new Uint8Array(deflateSync(data, {level}))), data);
    }
    assert.equal(inflate('ATTR', new Uint8Array(deflateSync(new Uint8Array(0)))).length, 0);
    const z = new Uint8Array(deflateSync(data));
    const flipped = z.slice();
    flipped[flipped.length - 1] ^= 1;
    const bad = [[new Uint8Array([...z, 0]), /1 bytes after the end/], [z.subarray(0, z.length - 1), /truncated/],
        [z.subarray(0, z.length - 9), /deflate/], [flipped, /Adler-32/], [z.subarray(0, 3), /shorter/],
        [Uint8Array.of(0x79, ...z.subarray(1)), /not a zlib header/]];
    for (const [payload, why] of bad) {
        assert.throws(() => inflate('ATTR', payload), (e) => e instanceof StreamError && e.section === 'ATTR'
            && why.test(e.message), String(why));
    }
});
