import type {DecodedMap, Feature} from '../pmcdt.js';

export interface PickedFeature {
    /** feature index in the stream drawn */
    index: number;
    id: unknown;
    properties: Record<string, unknown>;
}

export interface StreamTiming {
    url: string;
    bytes: number;
    fetchMs: number;
    decodeMs: number;
    uploadMs: number;
    /** from the response's body to the end of the first frame that drew the stream */
    responseToFrameMs?: number;
}

export interface PmcdtLayerOptions {
    url: string;
    id?: string;
    bbox?: boolean;
    color?: (feature: Feature, index: number) => number[];
    edgeColor?: number[] | null;
    opacity?: number;
    worker?: boolean;
    onStream?: (info: StreamTiming & {features: number}) => void;
}

/** A MapLibre custom layer (CustomLayerInterface) drawing pmcdt streams' triangles. */
export class PmcdtLayer {
    constructor(options: PmcdtLayerOptions);
    readonly id: string;
    readonly type: 'custom';
    readonly renderingMode: '2d';
    stats: {streams: number, requests: number, last: StreamTiming | null, error?: string};
    onAdd(map: unknown, gl: WebGLRenderingContext | WebGL2RenderingContext): void;
    onRemove(map: unknown, gl: WebGLRenderingContext | WebGL2RenderingContext): void;
    render(gl: WebGLRenderingContext | WebGL2RenderingContext, args: unknown): void;
    refresh(): Promise<void>;
    setMap(map: DecodedMap): void;
    pick(point: {x: number, y: number} | [number, number]): PickedFeature | null;
    featureAt(lon: number, lat: number): PickedFeature | null;
}

/** `maplibregl`: the maplibre-gl namespace (its addProtocol is called). */
export function addPmcdtProtocol(
    maplibregl: {addProtocol(name: string, loadFn: (params: any, abortController: AbortController) => Promise<any>): void},
    options?: {name?: string, worker?: boolean}): void;
export function followView(map: unknown, sourceId: string, base: string, options?: {name?: string}): () => void;
export function viewUrl(base: string, map: {getBounds(): {getWest(): number, getSouth(): number,
    getEast(): number, getNorth(): number}}): string;
