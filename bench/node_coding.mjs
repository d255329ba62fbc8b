// Times the NODE section's decoding (docs/format.md 5.1) of streams given as files, in node:
// bench/node_coding.py writes the files (pairs: the same nodes in two codings) and reads the
// JSON line this prints.   node bench/node_coding.mjs RUNS FILE.pmcdt...
// The two files of a pair are timed alternately; each decode is repeated until RUNS rounds
// and 0.2 s have passed after as long a warm-up (the JIT's optimising tier needs it).
import {readFileSync} from 'node:fs';
import {unpack, version} from '../web/src/container.js';
import {parseHeader} from '../web/pmcdt.js';
import {decodeNodesCompact} from '../web/src/compact.js';

const [runs, ...files] = process.argv.slice(2);
const streams = files.map((f) => {
    const bytes = new Uint8Array(readFileSync(f)), s = unpack(bytes);
    return {node: s.NODE, minor: version(bytes)[1], n: parseHeader(s.HEAD).counts.nodes};
});
const least = (t) => Math.min(...t); // the least disturbed run on a shared machine
const out = [];
for (let i = 0; i < streams.length; i += 2) {
    const pair = [streams[i], streams[i + 1]], times = [[], []];
    for (const phase of ['warm', 'timed']) {
        const start = performance.now();
        for (let r = 0; r < Number(runs) || performance.now() - start < 200; r++) {
            pair.forEach((s, k) => {
                const t0 = performance.now();
                decodeNodesCompact(s.node, s.n, s.minor);
                if (phase === 'timed') times[k].push(performance.now() - t0);
            });
        }
    }
    out.push(least(times[0]), least(times[1]));
}
console.log(JSON.stringify(out));
