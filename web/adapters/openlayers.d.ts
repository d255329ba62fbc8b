import type FeatureFormat from 'ol/format/Feature.js';
import type {FeatureLike} from 'ol/Feature.js';
import type {ProjectionLike} from 'ol/proj.js';
import type {Extent} from 'ol/extent.js';
import type {DecodedMap} from '../pmcdt.js';

export const ID_PROPERTY: 'pmcdt:id';

/** An ol/format reader of pmcdt streams (ArrayBuffers). */
export class PmcdtFormat extends FeatureFormat {
    constructor();
    lastMap: DecodedMap | null;
    decoded(source: ArrayBuffer): DecodedMap;
}

export function bboxUrl(base: string): (extent: Extent, resolution: number, projection: ProjectionLike) => string;
export function featureColor(feature: FeatureLike): string;
