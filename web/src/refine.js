// The viewer refining on zoom (docs/levels.md): the whole map's coarsest level first
// (`map?level=0`, a small first picture), then only the refinements the view needs as the user
// zooms in (`map?from=K&level=L`), each inserted into the triangulation the page holds.
// Nothing already held is downloaded again, and panning costs nothing.

import {openProgressive} from './progressive.js';

/** A level serves a view when its tolerance is at most this many of the view's pixels. */
export const LEVEL_PIXELS = 1.5;

/**
 * The coarsest level that serves a view of `cellsPerPixel` grid cells per pixel.
 * @param {number[]} tolerances  every level's tolerance in grid cells, coarsest first (last 0)
 * @param {number} cellsPerPixel
 * @returns {number}
 */
export function levelFor(tolerances, cellsPerPixel) {
    const k = tolerances.findIndex((t) => t <= LEVEL_PIXELS * cellsPerPixel);
    return k < 0 ? tolerances.length - 1 : k;
}

/** One collection's progressive map as the viewer holds it. */
export class LevelStream {
    /** @param {URL} mapUrl  the collection's `/map` URL (no bbox: the whole map) */
    constructor(mapUrl) {
        this.url = mapUrl;
        this.pm = null;  // the ProgressiveMap (web/src/progressive.js) once level 0 is in
    }

    /** The grid of the map (null before level 0): `{origin, scale, crs}`. */
    get grid() {
        return this.pm ? this.pm.base.header.grid : null;
    }

    /** The URL of the next step for a view of `cellsPerPixel` (null: nothing to fetch). */
    next(cellsPerPixel) {
        const u = new URL(this.url);
        if (this.pm === null) {
            u.searchParams.set('level', '0');
            return u;
        }
        const want = levelFor(this.pm.tolerances, cellsPerPixel);
        if (want <= this.pm.level) return null;
        u.searchParams.set('from', String(this.pm.level));
        u.searchParams.set('level', String(want));
        return u;
    }

    /**
     * Take the answer of `next()`'s URL: level 0, or refinements from the level held.
     * @param {ArrayBuffer} bytes
     * @returns {object} the map now held, as `decodeSync` gives a map (plus `level`)
     */
    take(bytes) {
        if (this.pm === null) this.pm = openProgressive(bytes);
        else this.pm.refine(bytes);
        return this.pm.map();
    }
}
