// Test fixtures made by the Python reference encoder at test time (no
// committed binaries).  Python is PMCDT_PYTHON, else the repository's .venv,
// else python3; the tests that need it skip when none can import pmcdt.
import {spawnSync} from 'node:child_process';
import {existsSync, mkdtempSync, readFileSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const repo = join(here, '..', '..');

function findPython() {
    const candidates = [process.env.PMCDT_PYTHON, join(repo, '.venv', 'bin', 'python'), 'python3'];
    for (const py of candidates) {
        if (!py || (py.includes('/') && !existsSync(py))) continue;
        const r = spawnSync(py, ['-c', 'import pmcdt'], {encoding: 'utf8'});
        if (r.status === 0) return py;
    }
    return null;
}

let cache;

/** {dir, read(name) -> Uint8Array, json(name)} or {skip: reason}. */
export function fixtures() {
    if (cache) return cache;
    const py = findPython();
    if (!py) {
        cache = {skip: 'no Python with pmcdt importable (set PMCDT_PYTHON)'};
        return cache;
    }
    const dir = mkdtempSync(join(tmpdir(), 'pmcdt-web-'));
    process.on('exit', () => rmSync(dir, {recursive: true, force: true}));
    const r = spawnSync(py, [join(here, 'make_fixtures.py'), dir], {encoding: 'utf8'});
    if (r.status !== 0) throw new Error(`make_fixtures.py failed:\n${r.stderr}`);
    cache = {
        dir,
        read: (name) => new Uint8Array(readFileSync(join(dir, name))),
        json: (name) => JSON.parse(readFileSync(join(dir, name), 'utf8')),
    };
    return cache;
}

export function hexBytes(hex) {
    const out = new Uint8Array(hex.length / 2);
    for (let i = 0; i < out.length; i++) out[i] = parseInt(hex.substr(2 * i, 2), 16);
    return out;
}
