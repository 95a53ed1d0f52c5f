// Types of gltf-tdct/three.
import type { BufferAttribute, BufferGeometry, Group, Mesh, SkinnedMesh } from 'three';
import type { GLTF, GLTFLoader, GLTFLoaderPlugin, GLTFParser } from 'three/examples/jsm/loaders/GLTFLoader.js';

/** A load failure caused by EXT_tdct_compression data; the message names the glTF object. */
export declare class TDCTLoadError extends Error {}

export interface TDCTLoaderPluginOptions {
  /** The bytes of a motion stream's bufferView to decode instead of the parser's (a prefix: progressive loading). */
  streamBytes?: (bufferView: number) => Uint8Array | null;
}

/** GLTFLoader plugin: loader.register((parser) => new TDCTLoaderPlugin(parser)). */
export declare class TDCTLoaderPlugin implements GLTFLoaderPlugin {
  constructor(parser: GLTFParser, options?: TDCTLoaderPluginOptions);
  readonly name: 'EXT_tdct_compression';
  readonly parser: GLTFParser;
  beforeRoot(): Promise<void> | null;
  /** Loads a mesh with compressed primitives (the parser's own loadMesh), then fills their morph targets. */
  loadMesh(meshIndex: number): Promise<Group | Mesh | SkinnedMesh> | null;
}

export interface TDCTPrimitiveState {
  where: string;
  mesh: number;
  primitive: number;
  geometry: BufferGeometry;
  /** Levels of detail, coarse to fine (empty without EXT_tdct_compression.lod). */
  vertexCounts: number[];
  /** The index attribute of each level, coarse to fine: geometry.setIndex(levelIndices[l]) draws level l. */
  levelIndices: BufferAttribute[];
  layerByteOffsets: number[];
  layerCount: number;
  layersDecoded: number;
  /** Stream bytes the last decode was given, and how long it took (ms). */
  bytes: number;
  decodeMs: number;
}

export interface TDCTTracksState {
  animation: number;
  bytes: number;
  decodeMs: number;
}

export interface TDCTState {
  primitives: TDCTPrimitiveState[];
  tracks: TDCTTracksState[];
  /** Re-decodes every primitive from new stream bytes (longer prefixes), in place. */
  refine(streamBytes: (bufferView: number) => Uint8Array | null): void;
}

/** What the plugin decoded for a loaded glTF, or undefined when nothing was compressed. */
export declare function getTDCTState(gltf: GLTF): TDCTState | undefined;

export interface TDCTProgressUpdate {
  /** The last layer decoded (0-based) and the number of layers of the longest stream. */
  layer: number;
  layers: number;
  /** Bytes of the file received so far, and the file size. */
  bytes: number;
  total: number;
}

/** Loads a GLB progressively with HTTP Range requests (layerByteOffsets); see three.js. */
export declare function loadTDCTProgressive(
  loader: GLTFLoader,
  url: string,
  options?: { onUpdate?: (gltf: GLTF, update: TDCTProgressUpdate) => void; fetchOptions?: RequestInit }
): Promise<{ gltf: GLTF; done: Promise<GLTF> }>;
