// What every adapter does with a stream URL: fetch it, decode it (off the main thread by
// default) and time both.

import {decode, decodeInWorker} from '../pmcdt.js';

/**
 * Fetches a pmcdt stream and decodes it.
 * @param {string | URL} url
 * @param {{signal?: AbortSignal, worker?: boolean}} [options]  `worker` (default true):
 *   decode in the shared Web Worker
 * @returns {Promise<{map: object, bytes: number, fetchMs: number, decodeMs: number,
 *   tResponse: number}>}  `tResponse`: performance.now() when the body was in hand
 * @throws {Error} naming the URL and the status of an answer that is not 2xx
 */
export async function fetchMap(url, {signal, worker = true} = {}) {
    const t0 = performance.now();
    const response = await fetch(url, {signal});
    if (!response.ok) throw new Error(`pmcdt: ${url} answered ${response.status}`);
    const buffer = await response.arrayBuffer(), bytes = buffer.byteLength;
    const tResponse = performance.now();
    const map = await (worker ? decodeInWorker(buffer) : decode(buffer));
    return {map, bytes, fetchMs: tResponse - t0, decodeMs: performance.now() - tResponse, tResponse};
}
