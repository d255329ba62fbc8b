// The module Web Worker behind decodeInWorker (pmcdt.js): decodes each stream it is sent and
// posts the map back with its typed arrays transferred (no copy).  Messages in:
// {id, data: ArrayBuffer | ArrayBufferView}; out: {id, map} or {id, error: {name, message,
// section}}.

import {decodeSync} from '../pmcdt.js';

self.onmessage = (event) => {
    const {id, data} = event.data;
    let map;
    try {
        map = decodeSync(data);
    } catch (e) {
        self.postMessage({id, error: {name: e.name, message: e.message, section: e.section ?? null}});
        return;
    }
    const buffers = new Set();
    for (const v of Object.values(map)) if (ArrayBuffer.isView(v)) buffers.add(v.buffer);
    self.postMessage({id, map}, [...buffers]);
};
