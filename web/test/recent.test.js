// The region decoder's features by last use (src/compact.js RecentUse) against a plain
// move-to-front list, on random uses and ranks.
import {test} from 'node:test';
import assert from 'node:assert/strict';
import {RecentUse} from '../src/compact.js';

test('RecentUse gives the feature of each rank as a move-to-front list does', () => {
    let seed = 12345;
    const rand = (n) => {
        seed = (seed * 1103515245 + 12345) >>> 0;
        return (seed >>> 8) % n;
    };
    for (let round = 0; round < 20; round++) {
        const uses = 1 + rand(400);
        const recent = new RecentUse(uses), list = [];
        let next = 0;
        for (let u = 0; u < uses; u++) {
            let f;
            if (list.length && rand(3)) {
                const rank = rand(list.length);
                f = list.splice(list.length - 1 - rank, 1)[0];
                assert.equal(recent.takeRank(rank), f, `round ${round}, use ${u}, rank ${rank}`);
            } else {
                f = next++;
            }
            list.push(f);
            recent.push(f);
            assert.equal(recent.size, list.length);
        }
    }
});
