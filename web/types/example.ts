// Compiled by `tsc --noEmit` in the node tests: the declarations must describe the API as a
// TypeScript user calls it.
import {decode, decodeInWorker, decodeSync, StreamError, type DecodedMap} from '../pmcdt.js';
import {PmcdtLayer, addPmcdtProtocol, followView} from '../adapters/maplibre.js';
import {PmcdtFormat, bboxUrl, featureColor, ID_PROPERTY} from '../adapters/openlayers.js';
import {featureStyle, pmcdtLayer} from '../adapters/leaflet.js';
import {PmcdtDeck, binaryPolygons} from '../adapters/deckgl.js';
import {Deck, MapView} from '@deck.gl/core';
import {SolidPolygonLayer} from '@deck.gl/layers';
import * as maplibregl from 'maplibre-gl';
import VectorSource from 'ol/source/Vector.js';
import VectorLayer from 'ol/layer/Vector.js';
import {bbox} from 'ol/loadingstrategy.js';
import {Fill, Style} from 'ol/style.js';

export async function triangles(url: string): Promise<number> {
    const buffer = await (await fetch(url)).arrayBuffer();
    const map: DecodedMap = await decodeInWorker(buffer.slice(0), {transfer: true});
    const again = decodeSync(new Uint8Array(buffer));
    try {
        await decode(buffer);
    } catch (e) {
        if (e instanceof StreamError) console.log(e.section);
    }
    return map.triangles.length / 3 + again.header.counts.triangles;
}

export function maplibreMap(container: HTMLElement): maplibregl.Map {
    const map = new maplibregl.Map({container, style: {version: 8, sources: {}, layers: []}});
    const layer = new PmcdtLayer({url: '/collections/counties/map', opacity: 0.9,
        color: (f) => (String(f.id).startsWith('0') ? [200, 0, 0] : [0, 0, 200])});
    map.on('load', () => {
        map.addLayer(layer);
        addPmcdtProtocol(maplibregl);
        map.addSource('c', {type: 'geojson', data: {type: 'FeatureCollection', features: []}});
        followView(map, 'c', '/collections/counties/map');
    });
    map.on('click', (e) => console.log(layer.pick(e.point)?.id));
    return map;
}

export function openlayersLayer(): VectorLayer {
    const source = new VectorSource({format: new PmcdtFormat(), url: bboxUrl('/collections/counties/map'),
        strategy: bbox});
    return new VectorLayer({source, style: (f) => new Style({fill: new Fill({color: featureColor(f)})})});
}

export const idOf = (f: {get(key: string): unknown}) => f.get(ID_PROPERTY);

declare const L: {geoJSON(data: unknown, options?: object): {addTo(map: unknown): unknown}};
export const leafletLayer = (map: unknown) => pmcdtLayer(L, '/collections/counties/map',
    {worker: false, style: featureStyle}).addTo(map);

export function deckglMap(parent: HTMLDivElement): Deck<MapView> {
    const pm = new PmcdtDeck(SolidPolygonLayer, {url: '/collections/counties/map',
        color: (f) => (String(f.id).startsWith('0') ? [200, 0, 0] : [0, 0, 200]), layerProps: {opacity: 0.8}});
    const deck = new Deck({parent, views: new MapView(), controller: true,
        initialViewState: {longitude: -95, latitude: 37, zoom: 3},
        onViewStateChange: pm.viewChanged, onResize: pm.viewChanged,
        getTooltip: (info) => String(pm.featureOf(info)?.id ?? '') || null,
        onLoad: () => void pm.attach(deck)});
    return deck;
}

export const polygonsOf = (map: DecodedMap): number => binaryPolygons(map).attributes.indices.length / 3;
