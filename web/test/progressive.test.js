// Progressive streams (docs/format.md section 10) against the Python decoder: every level of
// every test map node for node, edge for edge and triangle for triangle; prefix + refinements
// give each level; corrupt refinements are rejected naming the section.
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {spawnSync} from 'node:child_process';
import {existsSync, mkdtempSync, readFileSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';
import {decodeProgressive, openProgressive, isProgressive} from '../src/progressive.js';
import {StreamError} from '../src/errors.js';

const here = dirname(fileURLToPath(import.meta.url));
const repo = join(here, '..', '..');
const python = [process.env.PMCDT_PYTHON, join(repo, '.venv', 'bin', 'python')]
    .find((p) => p && existsSync(p));

// Python writes, per map, the progressive stream, its level_stream(0), refinement_stream(0),
// a stream with a corrupt refinement, and every level's state as the Python decoder has it.
const SCRIPT = `
import json, sys, warnings
from pathlib import Path
import numpy as np
warnings.simplefilter("ignore")
import pmcdt
from pmcdt.codec import progressive as P
from pmcdt.levels.stream import encode_progressive
out = Path(sys.argv[1])
data_dir = Path(sys.argv[2])
maps = {"nl": ("real/nl-gemeenten.topo.json", "gm_features", 3),
        "columbus": ("real/columbus/columbus.shp", None, 3),
        "nested": ("synthetic/nested.geojson", None, None)}
for name, (path, layer, levels) in maps.items():
    pm = pmcdt.read(data_dir / path, layer=layer, on_error="warn")
    data = encode_progressive(pm, levels=levels, progress=False)
    (out / f"{name}.pmcdt").write_bytes(data)
    (out / f"{name}-0.pmcdt").write_bytes(P.level_stream(data, 0))
    (out / f"{name}-from0.pmcdt").write_bytes(P.refinement_stream(data, 0))
    info = P.level_info(data)
    ref = {"prefix": [r["bytes"] for r in info], "levels": []}
    for k in range(len(info)):
        s = P.open_progressive(data, level=k).state
        ref["levels"].append({"points": s.points.ravel().tolist(), "edges": s.edges.ravel().tolist(),
                              "bits": s.bits.tolist(), "triangles": s.triangles.ravel().tolist(),
                              "face": s.triangle_face.tolist()})
    (out / f"{name}.json").write_text(json.dumps(ref))
    parts = P.split_stream(data)
    bad = bytearray(parts["refinements"][0]); bad[len(bad) // 2] ^= 0x55
    cut = [(t, parts["base"][t]) for t in P.BASE_TAGS] + [("LEVS", P.write_levels(parts["tolerances"]))]
    (out / f"{name}-bad.pmcdt").write_bytes(P._pack(cut + [("REFN", bytes(bad))] + [("REFN", r) for r in parts["refinements"][1:]] + [("ATTR", parts["attributes"])]))
    try:
        pmcdt.decode(P._pack(cut + [("REFN", bytes(bad))] + [("REFN", r) for r in parts["refinements"][1:]] + [("ATTR", parts["attributes"])]), level=1)
        (out / f"{name}-bad.txt").write_text("accepted")
    except P.StreamError as e:
        (out / f"{name}-bad.txt").write_text(e.section)
# The hostile cases of tests/test_progressive.py, with the stream they are made from.
sys.path.insert(0, str(data_dir.parent))
from test_progressive import hostile_cases, stream
(out / "hostile-base.pmcdt").write_bytes(stream("nl-gemeenten"))
cases = hostile_cases()
for i, (case, data, section, _) in enumerate(cases):
    (out / f"hostile-{i}.pmcdt").write_bytes(data)
(out / "hostile.json").write_text(json.dumps([[c[0], c[2]] for c in cases]))
`;

let dir = null;
function fixtures() {
    if (dir) return dir;
    dir = mkdtempSync(join(tmpdir(), 'pmcdt-progressive-'));
    process.on('exit', () => rmSync(dir, {recursive: true, force: true}));
    const r = spawnSync(python, ['-c', SCRIPT, dir, join(repo, 'tests', 'data')], {encoding: 'utf8'});
    if (r.status !== 0) throw new Error(`fixtures failed:\n${r.stderr}`);
    return dir;
}
const read = (name) => new Uint8Array(readFileSync(join(fixtures(), name)));
const skip = python ? false : 'no Python with pmcdt (set PMCDT_PYTHON)';

const key = (tri, t) => [tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]].sort((a, b) => a - b).join(',');

function sameLevel(m, ref) {
    assert.deepEqual(Array.from(m.points), ref.points);
    assert.deepEqual(Array.from(m.edges), ref.edges);
    assert.deepEqual(Array.from(m.edgeIsMap), ref.bits);
    const want = new Map();
    for (let t = 0; t < ref.face.length; t++) want.set(key(ref.triangles, t), ref.face[t]);
    const M = m.triangles.length / 3;
    assert.equal(M, want.size);
    for (let t = 0; t < M; t++) assert.equal(m.triangleFace[t], want.get(key(m.triangles, t)));
}

for (const name of ['nl', 'columbus', 'nested']) {
    test(`${name}: every level as the Python decoder has it`, {skip}, () => {
        const data = read(`${name}.pmcdt`), ref = JSON.parse(readFileSync(join(fixtures(), `${name}.json`)));
        assert.ok(isProgressive(data));
        ref.levels.forEach((lv, k) => sameLevel(decodeProgressive(data, {level: k}), lv));
        // A prefix up to each level decodes alone (features by index).
        ref.prefix.forEach((end, k) => sameLevel(decodeProgressive(data.subarray(0, end), {prefix: true}), ref.levels[k]));
    });

    test(`${name}: level 0, then only the refinements, gives the last level`, {skip}, () => {
        const ref = JSON.parse(readFileSync(join(fixtures(), `${name}.json`)));
        const pm = openProgressive(read(`${name}-0.pmcdt`));
        assert.equal(pm.level, 0);
        const coarse = pm.map();
        pm.refine(read(`${name}-from0.pmcdt`));
        sameLevel(pm.map(), ref.levels[ref.levels.length - 1]);
        assert.deepEqual(pm.map().features, coarse.features);
        assert.throws(() => pm.refine(read(`${name}-from0.pmcdt`)),
            (e) => e instanceof StreamError && e.section === 'BASE');
    });

    test(`${name}: a corrupt refinement is rejected as Python rejects it`, {skip}, () => {
        const section = readFileSync(join(fixtures(), `${name}-bad.txt`), 'utf8');
        const bad = read(`${name}-bad.pmcdt`);
        if (section === 'accepted') {
            decodeProgressive(bad, {level: 1});
        } else {
            assert.throws(() => decodeProgressive(bad, {level: 1}),
                (e) => e instanceof StreamError && e.section === section);
        }
    });
}

test('decode() of pmcdt.js reads a progressive stream (its finest level)', {skip}, async () => {
    const {decode} = await import('../pmcdt.js');
    const ref = JSON.parse(readFileSync(join(fixtures(), 'nl.json')));
    sameLevel(await decode(read('nl.pmcdt')), ref.levels[ref.levels.length - 1]);
});

test('the hostile progressive streams of the Python tests are rejected naming the same section', {skip}, () => {
    const cases = JSON.parse(readFileSync(join(fixtures(), 'hostile.json')));
    assert.ok(cases.length >= 10);
    cases.forEach(([name, section], i) => {
        const bytes = read(`hostile-${i}.pmcdt`);
        const run = section === 'BASE' ? () => openProgressive(read('hostile-base.pmcdt'), {level: 0}).refine(bytes)
            : () => decodeProgressive(bytes, {level: 1});
        assert.throws(run, (e) => {
            assert.ok(e instanceof StreamError, `${name}: ${e}`);
            assert.equal(e.section, section, `${name}: ${e.message}`);
            return true;
        });
    });
});
