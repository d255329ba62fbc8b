// Worker of bench/delaunay.py for delaunator: times `new Delaunator(coords)` only.
//
//   node delaunator_run.mjs POINTS.f64 REPEAT
//
// POINTS.f64 holds x0, y0, x1, y1, ... as little-endian float64 (written by the Python side).
// Prints one JSON line: times in seconds, the triangle and hull counts, and the peak RSS
// increase of the first call in bytes (VmHWM after minus VmRSS before, with VmHWM reset to
// VmRSS through /proc/self/clear_refs just before the call, as bench/_common.py does).
import { readFileSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import Delaunator from 'delaunator';

const [file, repeatArg] = process.argv.slice(2);
const repeat = Number(repeatArg ?? 5);
const version = createRequire(import.meta.url)('delaunator/package.json').version;

function statusKiB(field) {
    try {
        const m = readFileSync('/proc/self/status', 'utf8').match(new RegExp(`^${field}:\\s+(\\d+)`, 'm'));
        return m ? Number(m[1]) : null;
    } catch {
        return null;
    }
}

function resetPeak() {
    try {
        writeFileSync('/proc/self/clear_refs', '5');
        return true;
    } catch {
        return false;
    }
}

const buf = readFileSync(file);
if (buf.byteLength % 16 !== 0) throw new Error(`${file}: size ${buf.byteLength} is not a multiple of 16`);
// Copy into an aligned Float64Array (readFileSync's Buffer may sit at an unaligned offset of a
// pooled ArrayBuffer); the copy is made before any timing.  The files are little-endian, like
// every machine node runs on here; refuse a big-endian host rather than misread the points.
if (new Uint8Array(new Uint16Array([1]).buffer)[0] !== 1) throw new Error('big-endian host');
const coords = new Float64Array(buf.byteLength / 8);
new Uint8Array(coords.buffer).set(buf);

const times = [];
let triangles = 0, hull = 0, peak = null, resetOk = false;
for (let i = 0; i < repeat; i++) {
    if (globalThis.gc) globalThis.gc();
    let rssBefore = null;
    if (i === 0) {
        resetOk = resetPeak();
        rssBefore = statusKiB('VmRSS');
    }
    const t0 = process.hrtime.bigint();
    const d = new Delaunator(coords);
    const t1 = process.hrtime.bigint();
    if (i === 0) {
        const hwm = statusKiB('VmHWM');
        if (hwm !== null && rssBefore !== null) peak = Math.max(0, hwm - rssBefore) * 1024;
        triangles = d.triangles.length / 3;
        hull = d.hull.length;
    }
    times.push(Number(t1 - t0) / 1e9);
}
process.stdout.write(JSON.stringify({
    times, count: triangles, hull, peak, peak_method: resetOk ? 'VmHWM reset' : 'VmHWM (no reset)',
    version, node: process.version,
}) + '\n');
