// Node timings for bench/levels.py: the browser decoder on a progressive stream and on the
// single-level stream of the same map (the median of 5 runs each, milliseconds, as JSON); each
// refinement both ways: inserted into the coarser triangulation (`refine`) and with every node
// triangulated again (`scratch`, the decoder's reference path).
//   node bench/levels_node.mjs PROGRESSIVE.pmcdt SINGLE.pmcdt
import {readFileSync} from 'node:fs';
import {openProgressive} from '../web/src/progressive.js';
import {decodeSync} from '../web/pmcdt.js';

const [prog, single] = process.argv.slice(2).map((p) => new Uint8Array(readFileSync(p)));
const median = (xs) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
const runs = {single: [], level0: [], refine: [], scratch: []};
for (let rep = 0; rep < 6; rep++) {
    let t = performance.now();
    decodeSync(single);
    const s = performance.now() - t;
    t = performance.now();
    const pm = openProgressive(prog, {level: 0});
    const l0 = performance.now() - t;
    const steps = [];
    while (pm.pending.length) {
        t = performance.now();
        pm.apply(pm.pending.shift());
        steps.push(performance.now() - t);
    }
    const again = openProgressive(prog, {level: 0}), scratch = [];
    again.incremental = false;
    while (again.pending.length) {
        t = performance.now();
        again.apply(again.pending.shift());
        scratch.push(performance.now() - t);
    }
    if (rep === 0) continue;  // warm-up
    runs.single.push(s);
    runs.level0.push(l0);
    runs.refine.push(steps);
    runs.scratch.push(scratch);
}
const per = (rs) => rs[0].map((_, k) => median(rs.map((r) => r[k])));
console.log(JSON.stringify({single: median(runs.single), level0: median(runs.level0),
    refine: per(runs.refine), scratch: per(runs.scratch)}));
