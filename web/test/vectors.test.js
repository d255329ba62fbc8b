// Streams written by the encoders of earlier format versions (tests/data/vectors: 2.2
// single-level streams, a 2.3 progressive stream) with what the reference decoder of their day
// read from them: this decoder must still read exactly that (tests/test_format_versions.py
// checks the Python decoder on the same files).
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {readdirSync, readFileSync} from 'node:fs';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';
import {decode} from '../pmcdt.js';

const dir = join(dirname(fileURLToPath(import.meta.url)), '..', '..', 'tests', 'data', 'vectors');
const names = readdirSync(dir).filter((f) => f.endsWith('.pmcdt')).map((f) => f.slice(0, -6)).sort();
const key = (t) => [...t].sort((a, b) => a - b).join(',');

test('the vectors cover versions 2.2 and 2.3', () => {
    const versions = new Set(names.map((n) => readFileSync(join(dir, `${n}.pmcdt`)).readUInt16LE(10)));
    assert.ok(versions.has(2) && versions.has(3), [...versions].join());
});

for (const name of names) {
    test(`${name}: decodes to what it held`, async () => {
        const ref = JSON.parse(readFileSync(join(dir, `${name}.json`), 'utf8'));
        const d = await decode(new Uint8Array(readFileSync(join(dir, `${name}.pmcdt`))));
        assert.deepEqual(Array.from(d.points), ref.points.flat());
        assert.deepEqual(Array.from(d.steiner), ref.steiner);
        assert.equal(d.nOriginal, ref.nOriginal);
        const want = new Map(ref.triangles.map((t, i) => [key(t), ref.triangleFace[i]]));
        const M = d.triangles.length / 3;
        assert.equal(M, want.size);
        for (let t = 0; t < M; t++) assert.equal(d.triangleFace[t], want.get(key(d.triangles.subarray(3 * t, 3 * t + 3))));
        assert.deepEqual(Array.from(d.edges), ref.edges.flat());
        assert.deepEqual(Array.from(d.edgeIsMap), ref.edgeIsMap);
        assert.deepEqual(d.features, ref.features);
    });
}
