// Compiled by `tsc --noEmit` in the node tests: the progressive API as a TypeScript user
// calls it (level 0 first, then the refinements of a server's `map?from=K`).
import {decodeProgressive, isProgressive, openProgressive, type DecodedLevel,
    type ProgressiveMap} from '../pmcdt.js';

export async function coarseThenFine(url: string): Promise<number> {
    const first = await (await fetch(`${url}?level=0`)).arrayBuffer();
    if (!isProgressive(first)) throw new Error('not a progressive stream');
    const pm: ProgressiveMap = openProgressive(first, {maxNodes: 1 << 22});
    const coarse: DecodedLevel = pm.map();
    pm.refine(await (await fetch(`${url}?from=${pm.level}`)).arrayBuffer());
    const fine = pm.map();
    const again = decodeProgressive(first, {level: 0});
    return fine.triangles.length / 3 - coarse.triangles.length / 3 + again.tolerance + pm.tolerances.length;
}
