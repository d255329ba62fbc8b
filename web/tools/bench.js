// Decode time of .pmcdt streams in node, next to delaunator's plain
// triangulation of the same points (the anchor of issue 5).
//   node tools/bench.js FILE.pmcdt... [--runs 7] [--stages]
// Prints one line per file: bytes, nodes, triangles, and median milliseconds of
// decode(), of our exact canonical Delaunay alone, and of delaunator; with --stages, the
// mean milliseconds of each stage of decode() too.
import {readFileSync} from 'node:fs';
import Delaunator from 'delaunator';
import {decode, decodeSync} from '../pmcdt.js';
import {delaunay} from '../src/delaunay.js';

const args = process.argv.slice(2);
const ri = args.indexOf('--runs');
const runs = ri >= 0 ? Number(args.splice(ri, 2)[1]) : 7;
const si = args.indexOf('--stages');
const stages = si >= 0 ? args.splice(si, 1).length > 0 : false;

async function median(fn) {
    const t = [];
    for (let i = 0; i < runs + 1; i++) {
        const t0 = performance.now();
        await fn();
        t.push(performance.now() - t0);
    }
    t.shift(); // warm-up
    t.sort((a, b) => a - b);
    return t[t.length >> 1];
}

for (const file of args) {
    const bytes = new Uint8Array(readFileSync(file));
    const d = await decode(bytes);
    const n = d.points.length / 2;
    const X = new Float64Array(n), Y = new Float64Array(n), coords = new Float64Array(2 * n);
    for (let i = 0; i < n; i++) {
        X[i] = coords[2 * i] = d.points[2 * i];
        Y[i] = coords[2 * i + 1] = d.points[2 * i + 1];
    }
    const tDecode = await median(() => decode(bytes));
    const tOurs = await median(() => delaunay(X, Y));
    let dl;
    const tDelaunator = await median(() => { dl = new Delaunator(coords); });
    let stageMs;
    if (stages) {
        const timings = {};
        for (let i = 0; i < runs; i++) decodeSync(bytes, {timings});
        stageMs = Object.fromEntries(Object.entries(timings).map(([k, v]) => [k, +(v / runs).toFixed(2)]));
    }
    console.log(JSON.stringify({
        file, profile: d.profile, bytes: bytes.length, nodes: n, triangles: d.triangles.length / 3,
        delaunatorTriangles: dl.triangles.length / 3, decodeMs: +tDecode.toFixed(1),
        canonicalDelaunayMs: +tOurs.toFixed(1), delaunatorMs: +tDelaunator.toFixed(1),
        ratio: +(tDecode / tDelaunator).toFixed(2), stageMs,
    }));
}
