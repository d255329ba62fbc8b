// Every level of progressive streams, as the browser decoder has it, in one line of JSON per
// stream: per level a SHA-256 of its triangles (each as its three sorted "x,y" nodes and its
// feature, lines sorted) and its map-edge count, once refining by insertion and once with
// every node triangulated again (tests/test_progressive.py compares them with Python's).
//   node tools/levels_digest.js A.pmcdt [B.pmcdt ...]
import {readFileSync} from 'node:fs';
import {createHash} from 'node:crypto';
import {openProgressive} from '../src/progressive.js';

function digest(m) {
    const P = m.points, T = m.triangles, lines = [];
    for (let t = 0; t < T.length / 3; t++) {
        const v = [0, 1, 2].map((i) => [P[2 * T[3 * t + i]], P[2 * T[3 * t + i] + 1]]);
        v.sort((a, b) => a[0] - b[0] || a[1] - b[1]);
        lines.push(`${v.flat().join(',')},${m.triangleFace[t]}`);
    }
    lines.sort();
    let edges = 0;
    for (const b of m.edgeIsMap) edges += b;
    return {sha: createHash('sha256').update(lines.join('\n')).digest('hex'), edges};
}

for (const path of process.argv.slice(2)) {
    const data = new Uint8Array(readFileSync(path)), out = {};
    for (const incremental of [true, false]) {
        const pm = openProgressive(data, {level: 0});
        pm.incremental = incremental;
        const levels = [digest(pm.map())];
        while (pm.pending.length) {
            pm.apply(pm.pending.shift());
            levels.push(digest(pm.map()));
        }
        out[incremental ? 'inserted' : 'scratch'] = levels;
    }
    console.log(JSON.stringify(out));
}
