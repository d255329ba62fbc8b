// Decodes .pmcdt files with pmcdt.js and prints one JSON line per file:
//   {"file", "ok": true, "points", "nOriginal", "triangles", "triangleFace", "edges",
//    "edgeIsMap", "faces", "features", "columnTypes", "ms"}
// or {"file", "ok": false, "name", "section", "message"}.  With --errors-only,
// successful decodes print only {"file", "ok": true}; --max-inflated=N and --max-nodes=N set
// the decoder's limits.  Used by
// tests/test_browser_decoder.py to compare with the Python decoder.
import {readFileSync} from 'node:fs';
import {decode} from '../pmcdt.js';

const args = process.argv.slice(2);
const brief = args.includes('--errors-only');
const option = (name) => {
    const a = args.find((x) => x.startsWith(`--${name}=`));
    return a === undefined ? undefined : Number(a.slice(name.length + 3));
};
const limits = {};
if (option('max-inflated') !== undefined) limits.maxInflated = option('max-inflated');
if (option('max-nodes') !== undefined) limits.maxNodes = option('max-nodes');
for (const file of args.filter((a) => !a.startsWith('--'))) {
    const bytes = new Uint8Array(readFileSync(file));
    const t0 = performance.now();
    let line;
    try {
        const d = await decode(bytes, limits);
        const ms = performance.now() - t0;
        line = brief ? {file, ok: true} : {
            file, ok: true, ms, points: Array.from(d.points), nOriginal: d.nOriginal,
            triangles: Array.from(d.triangles), triangleFace: Array.from(d.triangleFace),
            edges: Array.from(d.edges), edgeIsMap: Array.from(d.edgeIsMap), faces: Array.from(d.faces),
            features: d.features, columnTypes: d.columnTypes,
        };
    } catch (e) {
        line = {file, ok: false, name: e.name, section: e.section ?? null, message: String(e.message)};
    }
    process.stdout.write(JSON.stringify(line) + '\n');
}
