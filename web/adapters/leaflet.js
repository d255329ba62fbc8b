// Leaflet adapter: a GeoJSON layer fed by pmcdt streams, a new bbox stream for every settled
// view.  Needs no import of leaflet: the page passes its `L` namespace in.

import {fetchMap} from '../src/fetch.js';
import {featureRgb, toGeoJSON} from '../src/geometry.js';

/** The default style: the feature's colour (the same as the other adapters'), thin borders. */
export function featureStyle(feature) {
    const [r, g, b] = featureRgb(feature.id);
    return {fillColor: `rgb(${r}, ${g}, ${b})`, fillOpacity: 1, color: '#3c3c3c', weight: 0.7};
}

/**
 * An `L.GeoJSON` layer showing a collection's pmcdt streams: on being added, and after every
 * `moveend`, it fetches `url` with the view's `bbox=` (CRS84), decodes it (in a worker by
 * default) and replaces its features by the stream's (MultiPolygons with their properties and
 * ids).  Fires `pmcdt:stream` ({url, bytes, decodeMs, features}) after each.
 *
 * @param {object} L  the leaflet namespace
 * @param {string} url  the collection's map URL, e.g. "/collections/counties/map"
 * @param {object} [options]  L.geoJSON options (style defaults to featureStyle), and
 *   `worker` (default true), `bbox` (default true; false: the whole map once)
 * @returns {object} the layer; `layer.stats` counts requests and streams drawn
 */
export function pmcdtLayer(L, url, {worker = true, bbox = true, ...options} = {}) {
    const layer = L.geoJSON(null, {style: featureStyle, ...options});
    layer.stats = {requests: 0, streams: 0};
    let seq = 0, map = null;
    const load = async () => {
        if (!map) return;
        const u = new URL(url, location.href);
        if (bbox) {
            const b = map.getBounds();
            const box = [Math.max(-180, b.getWest()), Math.max(-90, b.getSouth()), Math.min(180, b.getEast()),
                Math.min(90, b.getNorth())];
            u.searchParams.set('bbox', box.map((v) => +v.toFixed(7)).join(','));
        }
        const mine = ++seq;
        layer.stats.requests++;
        try {
            const {map: decoded, bytes, decodeMs} = await fetchMap(u, {worker});
            if (mine !== seq || !map) return;
            layer.clearLayers();
            layer.addData(toGeoJSON(decoded));
            layer.stats.streams++;
            layer.fire('pmcdt:stream', {url: u.href, bytes, decodeMs, features: decoded.features.length});
        } catch (e) {
            layer.stats.error = String(e.message ?? e);
            console.error(`pmcdt leaflet layer: ${layer.stats.error}`);
        }
    };
    layer.on('add', () => {
        map = layer._map;
        if (bbox) map.on('moveend', load);
        load();
    });
    layer.on('remove', () => {
        map?.off('moveend', load);
        map = null;
        seq++;
    });
    return layer;
}
