/** An L.GeoJSON layer fed by pmcdt streams (leaflet's types are not required). */
export function pmcdtLayer(L: {geoJSON(data: unknown, options?: object): any}, url: string,
    options?: {worker?: boolean, bbox?: boolean, [leafletOption: string]: unknown}): any;
export function featureStyle(feature: {id?: unknown}): {fillColor: string, fillOpacity: number,
    color: string, weight: number};
