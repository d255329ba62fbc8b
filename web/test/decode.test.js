import {test} from 'node:test';
import assert from 'node:assert/strict';
import {decode, StreamError, parseHeader} from '../pmcdt.js';
import {inflate} from '../src/container.js';
import {fixtures} from '../testlib/fixtures.js';
import {split, pack, deflate, writeHeader} from '../testlib/helpers.js';

const fx = fixtures();
const skip = fx.skip;

const key = (tri, t) => [tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]].sort((a, b) => a - b).join(',');

for (const name of ['small', 'compact', 'paper', 'grid', 'hybrid', 'conformed', 'steiner']) {
    test(`${name}: same map as the Python decoder`, {skip}, async () => {
        const ref = fx.json(`${name}.json`);
        const d = await decode(fx.read(`${name}.pmcdt`));
        assert.deepEqual(Array.from(d.points), ref.points.flat());
        assert.equal(d.nOriginal, ref.nOriginal);
        if (ref.steiner) assert.deepEqual(Array.from(d.steiner), ref.steiner);
        const want = new Map(ref.triangles.map((t, i) => [key(t.flat(), 0), ref.triangleFace[i]]));
        const M = d.triangles.length / 3;
        assert.equal(M, want.size);
        for (let t = 0; t < M; t++) assert.equal(d.triangleFace[t], want.get(key(d.triangles, t)));
        assert.deepEqual(Array.from(d.edges), ref.edges.flat());
        assert.deepEqual(Array.from(d.edgeIsMap), ref.edgeIsMap);
        assert.deepEqual(d.features, ref.features);
        // faces[] is the feature of each region, triangleFace its expansion.
        for (let t = 0; t < M; t++) assert.equal(d.triangleFace[t], d.faces[d.triangleRegion[t]]);
    });
}

async function header(s) {
    return parseHeader(s.HEAD);
}

async function withHeader(bytes, edit) {
    const s = split(bytes);
    const h = await header(s);
    edit(h);
    s.HEAD = writeHeader(h);
    return pack(s);
}

async function rejects(bytes, section, pattern) {
    await assert.rejects(decode(bytes), (e) => {
        assert.ok(e instanceof StreamError, String(e));
        assert.equal(e.section, section, e.message);
        assert.match(e.message, pattern);
        return true;
    });
}

test('header counts that disagree with the data are rejected naming the section', {skip}, async () => {
    const good = fx.read('compact.pmcdt');
    await rejects(await withHeader(good, (h) => { h.counts.triangles += 1; }), 'NODE', /triangles/);
    await rejects(await withHeader(good, (h) => { h.counts.original -= 1; }), 'NODE', /original nodes/);
    await rejects(await withHeader(good, (h) => { h.counts.edges += 1; }), 'EDGE', /edges/);
    await rejects(await withHeader(good, (h) => { h.counts.map_edges += 1; }), 'EDGE', /map edges/);
    await rejects(await withHeader(good, (h) => { h.counts.regions += 1; }), 'FACE', /regions/);
    await rejects(await withHeader(good, (h) => { h.counts.features += 1; }), 'ATTR', /features/);
    await rejects(await withHeader(good, (h) => { h.counts.nodes += 1; }), 'NODE', /ends early|original/);
    await rejects(await withHeader(good, (h) => { h.profile = 'paper'; }), 'NODE', /deflate|bytes/);
    await rejects(await withHeader(good, (h) => { h.profile = 7; }), 'HEAD', /unknown profile/);
    await rejects(await withHeader(good, (h) => { h.counts.original = h.counts.nodes + 1; }),
        'HEAD', /original \d+ exceeds/);
    await rejects(await withHeader(good, (h) => { h.counts.edges = 2 ** 41; }), 'HEAD', /2\^40 or more/);
    const s = split(good);
    s.HEAD = s.HEAD.subarray(0, 20);
    await rejects(pack(s), 'HEAD', /truncated/);
    s.HEAD = new Uint8Array([...split(good).HEAD, 0]);
    await rejects(pack(s), 'HEAD', /after the last field/);
});

test('paper streams: duplicate and out-of-grid nodes, bad seeds, bad bitmap', {skip}, async () => {
    const good = fx.read('paper.pmcdt');
    const s = split(good);
    const nodes = await inflate('NODE', s.NODE);
    const dup = nodes.slice();
    dup.set(dup.subarray(0, 8), 8); // node 1 := node 0
    await rejects(pack({...s, NODE: await deflate(dup)}), 'NODE', /duplicate points: 0 and 1/);
    const far = nodes.slice();
    new DataView(far.buffer).setUint32(8, 2 ** 30, true);
    await rejects(pack({...s, NODE: await deflate(far)}), 'NODE', /outside/);
    const face = await inflate('FACE', s.FACE);
    const wrong = face.slice();
    new DataView(wrong.buffer).setBigInt64(0, -5n, true); // a seed outside the map
    await rejects(pack({...s, FACE: await deflate(wrong)}), 'FACE', /not the vertex sum of a triangle/);
    await rejects(pack({...s, FACE: await deflate(face.subarray(1))}), 'FACE', /truncated seed/);
    const edge = await inflate('EDGE', s.EDGE);
    await rejects(pack({...s, EDGE: await deflate(edge.subarray(1))}), 'EDGE', /bytes, \d+ expected/);
    await rejects(pack({...s, EDGE: s.EDGE.subarray(0, 5)}), 'EDGE', /deflate/);
    await rejects(pack({...s, ATTR: await deflate(new TextEncoder().encode('[1, 2]'))}, 2, 1), 'ATTR',
        /attribute table/);
});

test('a constraint the stream does not carry as a map edge is rejected (paper CONS)', {skip}, async () => {
    const good = fx.read('paper.pmcdt');
    const s = split(good);
    const h = await header(s);
    h.counts.constraints = 1;
    s.HEAD = writeHeader(h);
    // An edge of the triangulation that is not a map edge: the triangulation stays the same,
    // but a constraint must be a map edge.
    const d = await decode(good);
    let e = 0;
    while (d.edgeIsMap[e]) e++;
    s.CONS = await deflate(new Uint8Array(new Uint32Array([d.edges[2 * e], d.edges[2 * e + 1]]).buffer));
    await rejects(pack(s), 'CONS', /not marked as a map edge/);
    s.CONS = await deflate(new Uint8Array(new Uint32Array([0, 1e6]).buffer));
    await rejects(pack(s), 'CONS', /does not exist/);
});
