// The TypeScript declarations (pmcdt.d.ts, adapters/*.d.ts) checked by the compiler: the
// example in types/ must compile, and a misuse must not.
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {spawnSync} from 'node:child_process';
import {mkdtempSync, rmSync, writeFileSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';

const web = join(dirname(fileURLToPath(import.meta.url)), '..');
const tsc = join(web, 'node_modules', 'typescript', 'bin', 'tsc');
const run = (args) => spawnSync(process.execPath, [tsc, ...args], {cwd: web, encoding: 'utf8'});

test('tsc --noEmit accepts the typed example of every entry point', () => {
    const r = run(['-p', join(web, 'types', 'tsconfig.json')]);
    assert.equal(r.status, 0, r.stdout + r.stderr);
});

test('tsc rejects a misuse of the declarations', () => {
    const dir = mkdtempSync(join(tmpdir(), 'pmcdt-types-'));
    try {
        const file = join(dir, 'bad.ts');
        writeFileSync(file, `import {decodeSync} from ${JSON.stringify(join(web, 'pmcdt.js'))};\n` +
            'export const n: string = decodeSync(new ArrayBuffer(8)).triangles;\n');
        const r = run(['--noEmit', '--strict', '--target', 'ES2022', '--module', 'ES2022',
            '--moduleResolution', 'bundler', '--skipLibCheck', file]);
        assert.notEqual(r.status, 0);
        assert.match(r.stdout, /TS2322: Type 'Int32Array.*' is not assignable to type 'string'/);
    } finally {
        rmSync(dir, {recursive: true, force: true});
    }
});

test('the package exports its entry points by name', async () => {
    const pmcdt = await import('pmcdt');
    for (const name of ['decode', 'decodeSync', 'decodeInWorker', 'StreamError', 'MEDIA_TYPE']) {
        assert.ok(name in pmcdt, name);
    }
    assert.match(import.meta.resolve('pmcdt/maplibre'), /\/web\/adapters\/maplibre\.js$/);
    assert.match(import.meta.resolve('pmcdt/openlayers'), /\/web\/adapters\/openlayers\.js$/);
    assert.match(import.meta.resolve('pmcdt/leaflet'), /\/web\/adapters\/leaflet\.js$/);
    assert.match(import.meta.resolve('pmcdt/deckgl'), /\/web\/adapters\/deckgl\.js$/);
    const {PmcdtFormat} = await import('pmcdt/openlayers');
    assert.equal(new PmcdtFormat().getType(), 'arraybuffer');
});
