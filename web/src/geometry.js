// What the web-map adapters need from a decoded map: its features as polygons (rings walked
// along the triangles' borders), lon/lat and Web Mercator coordinates, and one colour per
// feature id.

const CRS84 = new Set(['http://www.opengis.net/def/crs/OGC/1.3/CRS84',
    'http://www.opengis.net/def/crs/EPSG/0/4326', 'EPSG:4326', 'OGC:CRS84']);

/** Whether a stream's CRS (header.grid.crs) is longitude/latitude (CRS84 axis order). */
export function isLonLat(crs) {
    return crs === null || crs === undefined || CRS84.has(crs);
}

/** The EPSG code of an OGC CRS URI or "EPSG:n" text, or null. */
export function epsgCode(crs) {
    if (isLonLat(crs)) return 4326;
    const m = /(?:EPSG\/0\/|EPSG:)(\d+)$/.exec(String(crs));
    return m ? Number(m[1]) : null;
}

/**
 * The polygons of every feature, in the stream's CRS: `out[f]` is a list of polygons, each a
 * list of rings (outer ring first, counter-clockwise; holes clockwise), each ring a closed list
 * of [x, y].  One polygon per region (a region is one face of the map: its triangles are joined
 * across edges), its rings walked along the half-edges whose other side is another region.
 * @param {object} map  a decoded map
 * @returns {number[][][][][]}
 */
export function featurePolygons(map) {
    const T = map.triangles, H = map.halfedges, region = map.triangleRegion, P = map.points;
    const {origin, scale} = map.grid;
    const M = T.length / 3, R = map.faces.length;
    const next = (e) => (e % 3 === 2 ? e - 2 : e + 1);
    const border = (e) => H[e] < 0 || region[(H[e] / 3) | 0] !== region[(e / 3) | 0];
    const used = new Uint8Array(3 * M);
    const rings = Array.from({length: R}, () => []);
    for (let e0 = 0; e0 < 3 * M; e0++) {
        if (used[e0] || !border(e0) || map.faces[region[(e0 / 3) | 0]] < 0) continue;
        const ring = [];
        let area = 0, e = e0;
        do {
            used[e] = 1;
            const a = T[e];
            ring.push([origin[0] + P[2 * a] * scale[0], origin[1] + P[2 * a + 1] * scale[1]]);
            // The next border half-edge leaves e's end b: turn around b through the region.
            let n = next(e);
            while (!border(n)) n = next(H[n]);
            const b = T[n];
            area += P[2 * a] * P[2 * b + 1] - P[2 * b] * P[2 * a + 1];
            e = n;
        } while (e !== e0);
        ring.push(ring[0]);
        rings[region[(e0 / 3) | 0]].push({ring, area});
    }
    const out = Array.from({length: map.features.length}, () => []);
    for (let r = 0; r < R; r++) {
        const f = map.faces[r];
        if (f < 0 || !rings[r].length) continue;
        const list = rings[r].sort((p, q) => q.area - p.area); // the outer ring has the largest area
        out[f].push(list.map((x) => x.ring));
    }
    return out;
}

/**
 * The map's features as a GeoJSON FeatureCollection (MultiPolygons in the stream's CRS, which
 * is lon/lat for the bbox streams of CRS84 collections).
 * @returns {{type: 'FeatureCollection', features: object[]}}
 */
export function toGeoJSON(map) {
    const polygons = featurePolygons(map);
    return {
        type: 'FeatureCollection',
        features: map.features.map((f, k) => ({
            type: 'Feature', id: f.id, properties: {...(f.properties ?? {})},
            geometry: {type: 'MultiPolygon', coordinates: polygons[k]},
        })),
    };
}

/** Web Mercator of lon/lat as MapLibre's unit square: x, y in [0, 1], y down. */
export function mercatorUnit(lon, lat) {
    const s = Math.sin(Math.max(-85.051129, Math.min(85.051129, lat)) * Math.PI / 180);
    return [(lon + 180) / 360, 0.5 - Math.log((1 + s) / (1 - s)) / (4 * Math.PI)];
}

/**
 * A colour per feature id, the same in every stream and every adapter (FNV-1a of the id's
 * text): [r, g, b] in 0..255.
 * @param {*} id
 * @returns {[number, number, number]}
 */
export function featureRgb(id) {
    let h = 0x811c9dc5;
    const s = String(id);
    for (let i = 0; i < s.length; i++) {
        h ^= s.charCodeAt(i);
        h = Math.imul(h, 0x01000193) >>> 0;
    }
    return hslToRgb(h % 360, 42 + ((h >>> 9) % 24), 68 + ((h >>> 17) % 14));
}

function hslToRgb(h, s, l) {
    s /= 100;
    l /= 100;
    const a = s * Math.min(l, 1 - l);
    const f = (n) => {
        const k = (n + h / 30) % 12;
        return Math.round(255 * (l - a * Math.max(-1, Math.min(k - 3, 9 - k, 1))));
    };
    return [f(0), f(8), f(4)];
}
