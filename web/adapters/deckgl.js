// deck.gl adapter: the decoded triangles of a pmcdt stream handed to a SolidPolygonLayer as
// binary attributes with their own `indices`, so deck.gl draws them as they are (no earcut:
// the map arrives triangulated), one picking colour per feature; and a controller that asks
// for the view's bbox stream whenever the view settles.  Needs no import of deck.gl: the page
// passes in the SolidPolygonLayer class (from @deck.gl/layers).

import {fetchMap} from '../src/fetch.js';
import {featureRgb, isLonLat} from '../src/geometry.js';

/**
 * The drawn features of a decoded map as deck.gl binary polygon data: polygon p is feature
 * `features[p]`, its own vertices (lon/lat, the nodes of its triangles, copied per feature so
 * that each vertex has one feature's colour and picking colour) and its triangles as indices.
 * @param {object} map  a decoded map in lon/lat (CRS84)
 * @param {{color?: (feature: {id: *, properties: object}, index: number) => number[]}} [options]
 *   [r, g, b] or [r, g, b, a] in 0..255 (default: a colour per feature id)
 * @returns {{length: number, startIndices: Uint32Array, features: Int32Array, attributes: object}}
 */
export function binaryPolygons(map, {color = (feature) => featureRgb(feature.id)} = {}) {
    if (!isLonLat(map.grid.crs)) {
        throw new Error(`pmcdt deck.gl layer: the stream is in ${map.grid.crs}, not lon/lat: ` +
            'serve the collection in CRS84');
    }
    const T = map.triangles, face = map.triangleFace, P = map.points, {origin, scale} = map.grid;
    const M = T.length / 3, F = map.features.length, n = P.length / 2;
    // Triangles grouped by feature (a counting sort).
    const start = new Int32Array(F + 1);
    for (let t = 0; t < M; t++) if (face[t] >= 0) start[face[t] + 1]++;
    for (let f = 0; f < F; f++) start[f + 1] += start[f];
    const byFeature = new Int32Array(start[F]), fill = start.slice(0, F);
    for (let t = 0; t < M; t++) if (face[t] >= 0) byFeature[fill[face[t]]++] = t;
    // Each feature's vertices, numbered in the order its triangles meet them.
    const local = new Int32Array(n), stamp = new Int32Array(n).fill(-1);
    const vertexOf = new Int32Array(3 * byFeature.length); // at most 3 per triangle
    const indices = new Uint32Array(3 * byFeature.length);
    const starts = [], features = [];
    let V = 0, I = 0;
    for (let f = 0; f < F; f++) {
        if (start[f] === start[f + 1]) continue;
        starts.push(V);
        features.push(f);
        for (let i = start[f]; i < start[f + 1]; i++) {
            const t = byFeature[i];
            for (let j = 0; j < 3; j++) {
                const k = T[3 * t + j];
                if (stamp[k] !== f) {
                    stamp[k] = f;
                    local[k] = V;
                    vertexOf[V++] = k;
                }
                indices[I++] = local[k];
            }
        }
    }
    const positions = new Float64Array(2 * V), colors = new Uint8Array(4 * V);
    for (let v = 0; v < V; v++) {
        const k = vertexOf[v];
        positions[2 * v] = origin[0] + P[2 * k] * scale[0];
        positions[2 * v + 1] = origin[1] + P[2 * k + 1] * scale[1];
    }
    starts.push(V);
    for (let p = 0; p < features.length; p++) {
        const f = features[p], c = color(map.features[f], f);
        for (let v = starts[p]; v < starts[p + 1]; v++) {
            colors[4 * v] = c[0]; colors[4 * v + 1] = c[1]; colors[4 * v + 2] = c[2];
            colors[4 * v + 3] = c.length > 3 ? c[3] : 255;
        }
    }
    return {
        length: features.length, startIndices: Uint32Array.from(starts), features: Int32Array.from(features),
        attributes: {
            getPolygon: {value: positions, size: 2},
            getFillColor: {value: colors, size: 4, normalized: true},
            indices,
        },
    };
}

/** [west, south, east, north] of a deck.gl viewport, clamped to the Web Mercator range. */
export function viewBbox(viewport) {
    const [w, s, e, n] = viewport.getBounds();
    return [Math.max(-180, w), Math.max(-85.051129, s), Math.min(180, e), Math.min(85.051129, n)];
}

/**
 * A collection's pmcdt streams in a deck.gl Deck: each settled view (no view change or resize
 * for `settleMs`: call `viewChanged` from the Deck's onViewStateChange and onResize) fetches
 * `url` with the view's `bbox=`, decodes it (in a worker by default) and puts a
 * SolidPolygonLayer of its triangles in place of the previous one in `deck`'s layers.
 *
 * @example
 * import {SolidPolygonLayer} from '@deck.gl/layers';
 * const pm = new PmcdtDeck(SolidPolygonLayer, {url: '/collections/counties/map'});
 * const deck = new Deck({initialViewState, controller: true,
 *     onViewStateChange: pm.viewChanged, onResize: pm.viewChanged,
 *     getTooltip: (info) => pm.featureOf(info)?.id ?? null});
 * pm.attach(deck);
 */
export class PmcdtDeck {
    /**
     * @param {Function} SolidPolygonLayer  the class from @deck.gl/layers
     * @param {object} options
     * @param {string} options.url  the collection's map URL, without bbox
     * @param {string} [options.id]  the layer id (default "pmcdt")
     * @param {boolean} [options.bbox]  ask for the view's bbox (default true); false: the whole map once
     * @param {(feature: {id: *, properties: object}, index: number) => number[]} [options.color]
     * @param {boolean} [options.worker]  decode in a Web Worker (default true)
     * @param {number} [options.settleMs]  quiet time after a view change before a request (default 150)
     * @param {object} [options.layerProps]  more SolidPolygonLayer props (opacity, pickable, ...)
     * @param {(info: object) => void} [options.onStream]  called after each stream is put in a layer
     */
    constructor(SolidPolygonLayer, {url, id = 'pmcdt', bbox = true, color, worker = true, settleMs = 150,
        layerProps = {}, onStream = null}) {
        if (!url) throw new Error('PmcdtDeck: options.url is required');
        Object.assign(this, {SolidPolygonLayer, url, id, bbox, color, worker, settleMs, layerProps, onStream});
        this.deck = null;
        this.map = null; // the decoded map drawn
        this.data = null; // its binary polygons
        this.layer = null;
        this.stats = {requests: 0, streams: 0, last: null};
        this._seq = 0;
        this._timer = null;
        this._inflight = 0;
        this._controller = null;
        /** Call from the Deck's onViewStateChange and onResize: requests the view's stream once it settles. */
        this.viewChanged = () => {
            if (!this.bbox) return;
            clearTimeout(this._timer);
            this._timer = setTimeout(() => {
                this._timer = null;
                this.refresh();
            }, this.settleMs);
        };
    }

    /** Starts drawing into `deck` (its layers keep those of other ids) and requests a first stream. */
    attach(deck) {
        this.deck = deck;
        return this.refresh();
    }

    /** Stops: no more requests; the layer leaves the deck. */
    detach() {
        clearTimeout(this._timer);
        this._controller?.abort();
        this._seq++;
        if (this.deck) this.deck.setProps({layers: this._others()});
        this.deck = null;
    }

    _others() {
        return (this.deck?.props.layers ?? []).filter((l) => l && l.id !== this.id);
    }

    /** Requests the stream of the current view now. */
    async refresh() {
        if (!this.deck) return;
        const u = new URL(this.url, globalThis.location?.href ?? 'http://localhost/');
        const viewport = this.bbox ? this.deck.getViewports()[0] : null;
        if (viewport) u.searchParams.set('bbox', viewBbox(viewport).map((v) => +v.toFixed(7)).join(','));
        const seq = ++this._seq;
        this._controller?.abort();
        const controller = this._controller = new AbortController();
        this.stats.requests++;
        this._inflight++;
        try {
            const {map, bytes, fetchMs, decodeMs} = await fetchMap(u, {signal: controller.signal,
                worker: this.worker});
            if (seq !== this._seq || !this.deck) return;
            const tDecoded = performance.now();
            this.setMap(map);
            this.stats.last = {url: u.href, bytes, fetchMs, decodeMs, layerMs: performance.now() - tDecoded};
            this.stats.streams++;
            this.onStream?.({...this.stats.last, features: map.features.length});
        } catch (e) {
            if (e.name === 'AbortError') return;
            this.stats.error = String(e.message ?? e);
            console.error(`pmcdt deck.gl layer ${this.id}: ${this.stats.error}`);
        } finally {
            this._inflight--;
        }
    }

    /** Whether a request is waiting for the view to settle or on its way. */
    get busy() {
        return this._timer !== null || this._inflight > 0;
    }

    /** Draws a decoded map (as `decode` returns it) instead of the current one. */
    setMap(map) {
        const data = binaryPolygons(map, this.color ? {color: this.color} : {});
        this.map = map;
        this.data = data;
        this.layer = new this.SolidPolygonLayer({
            id: this.id, data, _normalize: false, filled: true, stroked: false, pickable: true,
            ...this.layerProps,
        });
        this.deck?.setProps({layers: [...this._others(), this.layer]});
    }

    /**
     * The feature of a deck.gl picking info of this layer (from `deck.pickObject` or an event), or null.
     * @returns {{index: number, id: *, properties: object} | null}
     */
    featureOf(info) {
        if (!info || !info.layer || info.layer.id !== this.id || !this.data || info.index < 0) return null;
        const f = this.data.features[info.index];
        if (f === undefined) return null;
        const feature = this.map.features[f];
        return {index: f, id: feature.id, properties: feature.properties ?? {}};
    }

    /** The feature drawn at a pixel of the deck's canvas, or null. */
    pick(x, y) {
        return this.featureOf(this.deck?.pickObject({x, y, layerIds: [this.id]}));
    }
}
