// TypeScript declarations of the <aniso-quad> web component (package "aniso-quad").
//
//   import 'aniso-quad';                        // registers <aniso-quad>
//   const el = document.querySelector('aniso-quad')!;   // typed as AnisoQuadElement
//   el.addEventListener('remeshed', (e) => console.log(e.detail.output.vertices));

/** Pipeline stages reported by `progress` events. */
export type AnisoQuadStage =
  | 'load'
  | 'clean'
  | 'curvature'
  | 'cross_field'
  | 'parameterization'
  | 'tracing'
  | 'elimination'
  | 'extraction'
  | 'metrics'
  | (string & {});

/** Names accepted by the `layers` attribute (comma separated). */
export type AnisoQuadLayer = 'input' | 'field' | 'singularities' | 'keptLines' | 'removedLines' | 'result' | 'edges';

export type AnisoQuadMode = 'anisotropic' | 'uniform';

/** Formats accepted by `export()`. */
export type AnisoQuadExportFormat = 'obj' | 'glb' | 'gltf';

/** What `load()` accepts: a File/Blob, bytes, or a URL (resolved against document.baseURI). */
export type AnisoQuadInput = File | Blob | ArrayBuffer | ArrayBufferView | string | URL;

/** The statistics JSON of the pipeline (DESIGN.md §2), the detail of `remeshed`. */
export interface AnisoQuadStatistics {
  input: {
    vertices: number;
    faces: number;
    components: number;
    boundary_loops: number;
    euler_characteristic: number;
    raw_vertices: number;
    raw_faces: number;
    repairs: Record<string, number>;
  };
  dense: { lines: number; nodes: number; spacing: number };
  eliminated_lines: number;
  singularities: number;
  singularity_indices?: Record<string, number>;
  mode: AnisoQuadMode;
  output: {
    vertices: number;
    faces: number;
    quads: number;
    triangles: number;
    other_polygons: number;
    boundary_edges: number;
    nonmanifold_edges: number;
    components: number;
    boundary_loops: number;
    euler_characteristic: number;
    target_vertices: number;
    target_reached: boolean;
    /** Every face was split into quads (`quads-only`). */
    quads_only: boolean;
    note: string;
  };
  /** Two-sided distances to the input, relative to the bounding-box diagonal. */
  error: { hausdorff: number; mean: number; rms: number };
  quality?: {
    quad_fraction: number;
    irregular_vertices: number;
    angle_deviation_deg: number;
    min_angle_deg: number;
    alignment_deg: number;
    alignment_edges: number;
  };
  timings_ms: Record<AnisoQuadStage | 'total', number>;
  peak_memory_mb: number;
  [key: string]: unknown;
}

/** Detail of the `progress` event. */
export interface AnisoQuadProgressDetail {
  stage: AnisoQuadStage;
  /** 0 … 1 within the stage. */
  fraction: number;
}

/** Detail of the `error` event (the same messages as the command-line tool). */
export interface AnisoQuadErrorDetail {
  /** 'InvalidInputError' | 'IOError' | 'ResourceLimitError' | 'CancelledError' | 'InternalError' | … */
  name: string;
  message: string;
}

/** The element's events ('progress' and 'error' replace the DOM's ProgressEvent / ErrorEvent types). */
export interface AnisoQuadEventMap extends Omit<HTMLElementEventMap, 'progress' | 'error'> {
  progress: CustomEvent<AnisoQuadProgressDetail>;
  remeshed: CustomEvent<AnisoQuadStatistics>;
  error: CustomEvent<AnisoQuadErrorDetail>;
}

/**
 * `<aniso-quad src="model.glb" target-vertices="2000" mode="anisotropic">`.
 * Attributes are mirrored as properties (kebab-case ↔ camelCase). Changing
 * `src` loads and remeshes, `target-vertices` only re-extracts (retarget),
 * `spacing` / `mode` / `alpha-n` / `alpha-v` / `quads-only` remesh the loaded model.
 * Removing the element from the DOM terminates its worker and frees its
 * WebGL resources. Events bubble and are composed.
 */
export declare class AnisoQuadElement extends HTMLElement {
  static readonly observedAttributes: string[];
  /** Attribute `src`: URL of an .obj / .gltf / .glb / .stl / .ply model. */
  src: string;
  /** Attribute `target-vertices` (default 2000). */
  targetVertices: number;
  /** Attribute `spacing`: dense line spacing / bbox diagonal; 0 = automatic (default). */
  spacing: number;
  /** Attribute `mode` (default 'anisotropic'). */
  mode: AnisoQuadMode | string;
  /** Attribute `alpha-n` (default 0.8). */
  alphaN: number;
  /** Attribute `alpha-v` (default 0.2). */
  alphaV: number;
  /** Boolean attribute `quads-only`: every face split into quads (100 %); the target counts the split mesh. */
  quadsOnly: boolean;
  /** Attribute `layers`: comma-separated AnisoQuadLayer names to show. */
  layers: string;
  /** Attribute `show`: short form, comma-separated of lines, removed, quads, field, singularities, input (`layers` wins). */
  show: string;
  /** The last statistics, null before the first result. */
  readonly stats: AnisoQuadStatistics | null;
  /** The three.js viewer (scene, camera, renderer) for advanced use; null while disconnected. */
  readonly viewer: unknown;

  /** Loads a model and remeshes it with the current attributes; resolves with the statistics. */
  load(input: AnisoQuadInput, name?: string): Promise<AnisoQuadStatistics>;
  /** Re-runs the pipeline on the loaded model with the current attributes. */
  remesh(): Promise<AnisoQuadStatistics>;
  /** The current result as a file: 'obj' (polygons, quads kept) or 'glb' / 'gltf' (triangulated + quad edges). */
  export(format?: AnisoQuadExportFormat): Promise<Blob>;
  /** Stops a running remesh (its promise rejects with CancelledError); the previous result stays. */
  cancel(): void;

  addEventListener<K extends keyof AnisoQuadEventMap>(
    type: K,
    listener: (this: AnisoQuadElement, ev: AnisoQuadEventMap[K]) => unknown,
    options?: boolean | AddEventListenerOptions,
  ): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject, options?: boolean | AddEventListenerOptions): void;
  removeEventListener<K extends keyof AnisoQuadEventMap>(
    type: K,
    listener: (this: AnisoQuadElement, ev: AnisoQuadEventMap[K]) => unknown,
    options?: boolean | EventListenerOptions,
  ): void;
  removeEventListener(type: string, listener: EventListenerOrEventListenerObject, options?: boolean | EventListenerOptions): void;
}

declare global {
  interface HTMLElementTagNameMap {
    'aniso-quad': AnisoQuadElement;
  }
}
