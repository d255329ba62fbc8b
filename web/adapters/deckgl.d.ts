import type {DecodedMap, Feature} from '../pmcdt.js';

export interface PickedFeature {
    /** feature index in the stream drawn */
    index: number;
    id: unknown;
    properties: Record<string, unknown>;
}

/** deck.gl binary polygon data: polygon p is feature `features[p]`, pre-triangulated by `indices`. */
export interface BinaryPolygons {
    length: number;
    startIndices: Uint32Array;
    features: Int32Array;
    attributes: {
        getPolygon: {value: Float64Array, size: 2};
        getFillColor: {value: Uint8Array, size: 4, normalized: true};
        indices: Uint32Array;
    };
}

export type FeatureColor = (feature: Feature, index: number) => number[];

export function binaryPolygons(map: DecodedMap, options?: {color?: FeatureColor}): BinaryPolygons;

/** [west, south, east, north] of a deck.gl viewport (anything with getBounds()). */
export function viewBbox(viewport: {getBounds(): number[]}): [number, number, number, number];

export interface PmcdtDeckOptions {
    url: string;
    id?: string;
    bbox?: boolean;
    color?: FeatureColor;
    worker?: boolean;
    settleMs?: number;
    /** more SolidPolygonLayer props */
    layerProps?: Record<string, unknown>;
    onStream?: (info: {url: string, bytes: number, fetchMs: number, decodeMs: number, layerMs: number,
        features: number}) => void;
}

/** The part of a deck.gl Deck the controller uses. */
export interface DeckLike {
    props: {layers?: unknown};
    setProps(props: any): void;
    getViewports(): {getBounds(): number[]}[];
    pickObject(options: {x: number, y: number, layerIds?: string[]}): unknown;
}

/** A collection's pmcdt streams drawn in a deck.gl Deck by a SolidPolygonLayer of their triangles. */
export class PmcdtDeck {
    /** `SolidPolygonLayer`: the class from @deck.gl/layers. */
    constructor(SolidPolygonLayer: new (props: any) => unknown, options: PmcdtDeckOptions);
    readonly id: string;
    map: DecodedMap | null;
    data: BinaryPolygons | null;
    layer: unknown;
    stats: {requests: number, streams: number, last: object | null, error?: string};
    readonly busy: boolean;
    /** Call from the Deck's onViewStateChange and onResize. */
    viewChanged: () => void;
    attach(deck: DeckLike): Promise<void>;
    detach(): void;
    refresh(): Promise<void>;
    setMap(map: DecodedMap): void;
    featureOf(info: unknown): PickedFeature | null;
    pick(x: number, y: number): PickedFeature | null;
}
