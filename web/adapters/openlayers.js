// OpenLayers adapter: an `ol/format` reader of pmcdt streams, so that
//   new VectorSource({format: new PmcdtFormat(), url: bboxUrl('/collections/x/map'), strategy: bbox})
// loads a stream for every extent the map needs.  Imports `ol` modules by their package names:
// with a bundler, or an import map in a plain page (web/README.md).

import FeatureFormat, {transformGeometryWithOptions} from 'ol/format/Feature.js';
import Feature from 'ol/Feature.js';
import MultiPolygon from 'ol/geom/MultiPolygon.js';
import {get as getProjection, transformExtent} from 'ol/proj.js';
import {decodeSync, MEDIA_TYPE} from '../pmcdt.js';
import {epsgCode, featurePolygons, featureRgb} from '../src/geometry.js';

/** The property that holds a feature's pmcdt id (OpenLayers ids would merge bbox clips). */
export const ID_PROPERTY = 'pmcdt:id';

/**
 * Reads a pmcdt stream (an ArrayBuffer) into OpenLayers features: one MultiPolygon per
 * feature (one polygon per face, holes included), its properties, and its id under
 * `ID_PROPERTY`.  Streams answered for a bbox hold the features clipped to it: the same
 * feature comes again, clipped otherwise, from the next extent, so OpenLayers' feature ids
 * (which would drop the later clip) are left unset.
 */
export class PmcdtFormat extends FeatureFormat {
    constructor() {
        super();
        this.dataProjection = getProjection('EPSG:4326');
        this.supportedMediaTypes = [MEDIA_TYPE];
        this._cache = new WeakMap(); // ArrayBuffer -> decoded map (readProjection, then readFeatures)
        /** The last decoded map (its header, counts, triangles). */
        this.lastMap = null;
    }

    getType() {
        return 'arraybuffer';
    }

    /** The decoded map of a stream (decoded once per buffer). */
    decoded(source) {
        let map = this._cache.get(source);
        if (!map) {
            map = decodeSync(source);
            this._cache.set(source, map);
        }
        this.lastMap = map;
        return map;
    }

    readProjection(source) {
        const map = this.decoded(source), code = epsgCode(map.grid.crs);
        const p = code ? getProjection(`EPSG:${code}`) : null;
        if (!p) {
            throw new Error(`PmcdtFormat: the stream's CRS ${map.grid.crs} is not known to OpenLayers: ` +
                'register it with ol/proj/proj4, or serve the collection in CRS84');
        }
        return p;
    }

    readFeatures(source, options) {
        const map = this.decoded(source);
        const opts = this.getReadOptions(source, options);
        const polygons = featurePolygons(map);
        return map.features.map((f, k) => {
            const geometry = transformGeometryWithOptions(new MultiPolygon(polygons[k]), false, opts);
            const feature = new Feature({...(f.properties ?? {}), geometry});
            feature.set(ID_PROPERTY, f.id);
            return feature;
        });
    }

    readFeature(source, options) {
        return this.readFeatures(source, options)[0] ?? null;
    }
}

/**
 * A VectorSource `url` function: `base` with the extent asked for as `bbox=` (CRS84).
 * @param {string} base  e.g. "/collections/counties/map"
 * @returns {(extent: number[], resolution: number, projection: object) => string}
 */
export function bboxUrl(base) {
    return (extent, resolution, projection) => {
        const [w, s, e, n] = transformExtent(extent, projection, 'EPSG:4326');
        const b = [Math.max(-180, w), Math.max(-90, s), Math.min(180, e), Math.min(90, n)];
        const u = new URL(base, globalThis.location?.href ?? 'http://localhost/');
        u.searchParams.set('bbox', b.map((v) => +v.toFixed(7)).join(','));
        return u.href;
    };
}

/** The colour of a feature read by PmcdtFormat, as CSS rgb(): the same as the other adapters'. */
export function featureColor(feature) {
    const [r, g, b] = featureRgb(feature.get(ID_PROPERTY));
    return `rgb(${r}, ${g}, ${b})`;
}
