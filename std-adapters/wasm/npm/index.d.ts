// Types of slicemask-wasm. A box of dimension D is 2·D numbers: the D low coordinates,
// then the D high ones ([x0, y0, x1, y1] in 2D); many boxes are such runs back to back.
// Pairs are flat too: [a0, b0, a1, b1, ...] with a < b. Every method that can fail throws
// an Error carrying the core's message, and leaves the index as it was.

/** Which build runs: WebAssembly simd128, or the scalar baseline. */
export type Variant = 'simd128' | 'baseline';
/** The dimension of an index: 2 or 3. */
export type Dims = 2 | 3;
/** What the automatic configuration optimises for. */
export type Workload = 'boxes' | 'pairs' | 'cells';
/** How the slice masks are stored. */
export type MaskLayout = 'slices' | 'prefix-suffix';
/** The order curve ids follow. */
export type IdOrder = 'hilbert' | 'morton' | 'sweep';

/** Where the module's bytes come from, if not the file beside the loader. */
export type WasmSource = BufferSource | WebAssembly.Module | Response | URL | string;

export interface LoadOptions {
  /** Force a build; by default simd128 when the engine validates it. */
  variant?: Variant;
  /** The .wasm of that build, if it is not beside the loader. */
  wasm?: WasmSource;
}

export interface IndexOptions {
  dims: Dims;
  /** The grid's domain: 2·dims numbers. Boxes outside it are still answered exactly. */
  domain: ArrayLike<number>;
  /** Slices per axis: one number for every axis, or one per axis. */
  slices: number | ArrayLike<number>;
  /** One summary bit per mask word, so queries skip empty words. Default false. */
  summaries?: boolean;
  /** Number objects internally along a curve at build time. Default false. */
  curveIds?: boolean;
  /** Default 'slices'. */
  layout?: MaskLayout;
  /** Curve ids along the Hilbert or Morton curve, or in sweep order (fast self pairs; implies curveIds). Default 'hilbert'. */
  idOrder?: IdOrder;
}

export interface BroadPhaseOptions {
  dims: Dims;
  domain: ArrayLike<number>;
  slices: number | ArrayLike<number>;
  /** The objects 0..n-1, 2·dims numbers each. */
  boxes: Float32Array;
}

/** A growable Binary Masks index holding every object's box. */
export declare class Index {
  /** An empty index (the factories in {@link SliceMask} take an options object). */
  constructor(
    dims: Dims,
    domain: Float32Array,
    slices: Uint32Array,
    summaries: boolean,
    curveIds: boolean,
    prefixSuffix: boolean,
    idOrder: IdOrder,
  );
  /** An index over `boxes` (ids 0..n-1) configured for `workload` by the core's chooser. */
  static auto(dims: Dims, boxes: Float32Array, workload: Workload): Index;
  readonly dims: Dims;
  /** Live objects. */
  readonly len: number;
  /** Object slots before the index grows. */
  readonly capacity: number;
  /** Slices per axis. */
  readonly slices: Uint32Array;
  /** The grid's domain, 2·dims numbers. */
  readonly domain: Float32Array;
  /** What the chooser picked (automatic indexes), else undefined. */
  readonly config: string | undefined;
  isEmpty(): boolean;
  /** Adds the boxes; returns their ids (the lowest free ones, in order). */
  insert(boxes: Float32Array): Uint32Array;
  /** Replaces the contents with the boxes, object i getting id i (fastest when every box moved). */
  build(boxes: Float32Array): void;
  /** Gives object ids[i] box i (a later entry for the same id wins). */
  move(ids: Uint32Array, boxes: Float32Array): void;
  /** Removes the objects (each id once). */
  remove(ids: Uint32Array): void;
  /** The axis the slots are in sweep order along (self pairs are fastest then), else undefined. */
  readonly sweepAxis: number | undefined;
  /** With curve ids: new slots along the curve from the current boxes (ids stay); restores sweepAxis. */
  reorder(): void;
  /** Objects whose boxes overlap `query` (closed boxes); `exact = false` gives the mask candidates. */
  queryBox(query: Float32Array, exact: boolean): Uint32Array;
  /** Many box queries in one call. */
  queryBoxes(queries: Float32Array, exact: boolean): BoxHits;
  /** How many objects each query box overlaps exactly. */
  countBoxes(queries: Float32Array): Uint32Array;
  /** The candidates of one cell (dims slice indices): the AND of its slice masks. */
  queryCell(cell: Uint32Array): Uint32Array;
  /** Self pairs, flat; `exact = false` gives the mask candidate pairs. */
  pairs(exact: boolean): Uint32Array;
  /** The number of exactly overlapping pairs. */
  countPairs(): number;
  /** Object `id`'s box. */
  boxOf(id: number): Float32Array;
  /** The live ids, ascending. */
  ids(): Uint32Array;
  /** Throws if the index is inconsistent. */
  validate(): void;
  /** Frees the WebAssembly memory now (otherwise when garbage collected). */
  free(): void;
}

/** The answers of many box queries: query q's ids are ids[offsets[q] .. offsets[q + 1]]. */
export declare class BoxHits {
  private constructor();
  /** n + 1 offsets into `ids`. */
  readonly offsets: Uint32Array;
  readonly ids: Uint32Array;
  free(): void;
}

/** Pair events over a fixed set of moving objects 0..n-1. */
export declare class BroadPhase {
  constructor(dims: Dims, domain: Float32Array, slices: Uint32Array, boxes: Float32Array);
  /** The grid chosen by the core's chooser for moving boxes and pairs. */
  static auto(dims: Dims, boxes: Float32Array): BroadPhase;
  readonly dims: Dims;
  readonly len: number;
  readonly slices: Uint32Array;
  readonly domain: Float32Array;
  readonly config: string | undefined;
  isEmpty(): boolean;
  /** Moves object ids[i] to box i; returns the pairs that started and stopped overlapping. */
  step(ids: Uint32Array, boxes: Float32Array): PairEvents;
  /** Every overlapping pair now, flat and sorted. */
  pairs(): Uint32Array;
  /** Throws if the broad phase is inconsistent. */
  validate(): void;
  free(): void;
}

/** What one step changed, flat pairs with a < b. */
export declare class PairEvents {
  private constructor();
  readonly started: Uint32Array;
  readonly stopped: Uint32Array;
  free(): void;
}

/** One loaded build. */
export interface SliceMask {
  readonly variant: Variant;
  /** The word kernel inside: 'simd128' or 'scalar'. */
  readonly backend: string;
  readonly Index: typeof Index;
  readonly BroadPhase: typeof BroadPhase;
  createIndex(options: IndexOptions): Index;
  autoIndex(dims: Dims, boxes: Float32Array, workload?: Workload): Index;
  createBroadPhase(options: BroadPhaseOptions): BroadPhase;
  autoBroadPhase(dims: Dims, boxes: Float32Array): BroadPhase;
}

/** Whether this engine runs WebAssembly simd128. */
export declare function simd128Supported(): boolean;

/** Loads a build (simd128 when supported, unless `options.variant` says otherwise). */
export declare function load(options?: LoadOptions): Promise<SliceMask>;
export default load;
