// TypeScript declarations of tdct_decoder.js, the WebAssembly build of the gltf-tdct runtime decoder.

export declare const TDCT_OK: 0;
export declare const TDCT_ERROR_INVALID_ARGUMENT: -1;
export declare const TDCT_ERROR_TRUNCATED: -2;
export declare const TDCT_ERROR_CORRUPT: -3;
export declare const TDCT_ERROR_UNSUPPORTED: -4;
export declare const TDCT_ERROR_BUFFER_TOO_SMALL: -5;
export declare const TDCT_ERROR_LIMITS: -6;

/** A tdct_result error code with the decoder's message. */
export declare class TdctError extends Error {
  readonly code: number;
  constructor(code: number, message: string);
}

/** tdct_stream_info: the validated header. */
export interface TdctStreamInfo {
  versionMajor: number;
  versionMinor: number;
  vertexCount: number;
  /** Including frame 0, the base the caller supplies. */
  frameCount: number;
  blockLength: number;
  clusterCount: number;
  channelCount: number;
  /** Per channel: 0 position, 1 normal, 2 tangent. */
  channelType: number[];
  channelStep: number[];
  layerCount: number;
  /** Complete layers inside the bytes given (0 if layer 0 is incomplete). */
  layersAvailable: number;
  layerEndBand: number[];
  /** Stream bytes needed to hold layers 0..j. */
  layerEndOffset: number[];
  scratchSize: number;
}

export interface TdctDecodeOptions {
  /** First frame written (frame 0 is the base itself). Default 0. */
  firstFrame?: number;
  /** Frames written; 0 or absent means all frames from firstFrame. */
  frameCount?: number;
  /** Decode at most this many layers; 0 or absent means every complete layer. */
  maxLayers?: number;
  /** Write value - base (morph target displacements) instead of values. */
  outputDeltas?: boolean;
  /**
   * Reconstruct only vertices [0, vertexCount) (a level of detail when vertices are ordered coarse to fine); the
   * base and the result then hold that many vertices. 0 or absent means all.
   */
  vertexCount?: number;
}

export interface TdctDecoder {
  /** Parses and validates the header; works on any prefix that holds it. Throws TdctError. */
  readInfo(stream: Uint8Array | ArrayBuffer): TdctStreamInfo;
  /**
   * Decodes a single-channel stream: `base` holds frame 0 (vertexCount x 3 floats); the result holds the
   * requested frames, frame-major, vertexCount x 3 floats each (vertexCount: the option, else the stream's).
   * Throws TdctError.
   */
  decode(stream: Uint8Array | ArrayBuffer, base: Float32Array, options?: TdctDecodeOptions): Float32Array;
  /** Decodes every channel: one base per stream channel in, one output per channel out. */
  decode(stream: Uint8Array | ArrayBuffer, base: Float32Array[], options?: TdctDecodeOptions): Float32Array[];
  /** tdct_result_string(): the message of a result code. */
  resultString(code: number): string;
}

/**
 * Instantiates the decoder. `source`: the tdct_decoder.wasm bytes, a compiled module, or its URL; by default the
 * tdct_decoder.wasm next to tdct_decoder.js.
 */
export declare function createTdctDecoder(
  source?: BufferSource | WebAssembly.Module | URL | string
): Promise<TdctDecoder>;
