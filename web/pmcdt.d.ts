// TypeScript declarations of the public API of pmcdt.js (checked by `tsc --noEmit` on
// types/example.ts in the node tests).

/** Grid of a stream: CRS coordinates of grid point (i, j) = origin + (i, j) * scale. */
export interface Grid {
    origin: [number, number];
    scale: [number, number];
    /** OGC CRS URI, or null for CRS84 */
    crs: string | null;
}

export interface Counts {
    nodes: number; original: number; triangles: number; edges: number; map_edges: number;
    constraints: number; regions: number; features: number;
}

export interface Header {
    profile: 'compact' | 'paper';
    grid: Grid;
    counts: Counts;
}

export interface Feature {
    id: unknown;
    properties?: Record<string, unknown>;
}

export type ColumnType = 'float' | 'datetime' | 'date' | 'bytes' | 'int';

/** A decoded stream. Node ids are stream positions. */
export interface DecodedMap {
    header: Header;
    profile: 'compact' | 'paper';
    grid: Grid;
    /** grid coordinates x0, y0, x1, y1, ... */
    points: Int32Array;
    /** 1 for Steiner points */
    steiner: Uint8Array;
    nOriginal: number;
    /** 3 node ids per counter-clockwise triangle (the canonical triangulation) */
    triangles: Int32Array;
    /** twin half-edge of each triangle side, -1 on the hull */
    halfedges: Int32Array;
    triangleRegion: Int32Array;
    /** feature index per triangle, -1 outside every feature */
    triangleFace: Int32Array;
    /** sorted (from, to) pairs, from < to */
    edges: Int32Array;
    edgeIsMap: Uint8Array;
    /** feature index of each region (-1: none) */
    faces: Int32Array;
    features: Feature[];
    columnTypes: Record<string, ColumnType>;
}

/** A stream that is corrupt, truncated, foreign or inconsistent. */
export class StreamError extends Error {
    constructor(section: string, message: string);
    /** HEAD, NODE, EDGE, CONS, FACE, ATTR, END or "container" */
    readonly section: string;
}

export const PROFILES: readonly ['compact', 'paper'];
export const MEDIA_TYPE: 'application/vnd.pmcdt';

/** This decoder's resource limits (a stream beyond them is rejected before it is decoded). */
export interface Limits {
    maxNodes?: number;
    maxInflated?: number;
    /** Profiling: milliseconds of each stage of the decode are added to this object. */
    timings?: Record<string, number>;
}

export function decode(data: ArrayBuffer | ArrayBufferView, limits?: Limits): Promise<DecodedMap>;
export function decodeSync(data: ArrayBuffer | ArrayBufferView, limits?: Limits): DecodedMap;
/** `decode` in a module Web Worker; `transfer` (default true) detaches the caller's buffer. */
export function decodeInWorker(data: ArrayBuffer | ArrayBufferView,
    options?: {transfer?: boolean, limits?: Limits}): Promise<DecodedMap>;
export function closeWorker(): void;
export function parseHeader(payload: Uint8Array | ArrayBuffer): Header;
export function gridToCrs(grid: Grid, i: number, j: number): [number, number];
export function crc32(bytes: Uint8Array, crc?: number): number;
export function delaunay(X: ArrayLike<number>, Y: ArrayLike<number>): {triangles: Int32Array, halfedges: Int32Array};

// ---- Progressive streams (docs/format.md section 10; web/src/progressive.js)

/** A level of a progressive stream: a decoded map plus its level and tolerance. */
export interface DecodedLevel extends DecodedMap {
    /** 0: the coarsest */
    level: number;
    /** in grid cells (0 for the exact, last level) */
    tolerance: number;
}

export interface ProgressiveOptions {
    /** apply the refinements up to this level (default: every one the data holds) */
    level?: number;
    /** `data` is a prefix of a stream up to a level's end: no attributes, no END */
    prefix?: boolean;
    maxNodes?: number;
    maxInflated?: number;
}

/** A progressive stream decoded up to a level, refined in place as more data comes. */
export class ProgressiveMap {
    /** the level held (0: the coarsest) */
    readonly level: number;
    /** every level's tolerance in grid cells, coarsest first (the last is 0) */
    readonly tolerances: number[];
    /** REFN payloads read but not applied yet */
    readonly pending: Uint8Array[];
    /** false: every refinement triangulates all nodes again (the same triangles) */
    incremental: boolean;
    /** the level held, as `decodeSync` gives a map */
    map(): DecodedLevel;
    /** apply a refinement stream (a server's `map?from=K` answer) */
    refine(data: ArrayBuffer | ArrayBufferView): void;
    /** apply one REFN payload */
    apply(payload: Uint8Array): void;
}

export function openProgressive(data: ArrayBuffer | ArrayBufferView,
    options?: ProgressiveOptions): ProgressiveMap;
export function decodeProgressive(data: ArrayBuffer | ArrayBufferView,
    options?: ProgressiveOptions): DecodedLevel;
/** whether `data` is a progressive stream (its framing only) */
export function isProgressive(data: ArrayBuffer | ArrayBufferView): boolean;
