// TypeScript declarations of tdct_decoder.js, the WebAssembly build of the gltf-tdct runtime decoder.

export declare const TDCT_OK: 0;
export declare const TDCT_ERROR_INVALID_ARGUMENT: -1;
export declare const TDCT_ERROR_TRUNCATED: -2;
export declare const TDCT_ERROR_CORRUPT: -3;
export declare const TDCT_ERROR_UNSUPPORTED: -4;
export declare const TDCT_ERROR_BUFFER_TOO_SMALL: -5;
export declare const TDCT_ERROR_LIMITS: -6;

/** Stream types (tdct_stream_type). */
export declare const TDCT_STREAM_MESH_MOTION: 0;
export declare const TDCT_STREAM_KEYED_TRACKS: 1;
/** Track kinds (tdct_track_kind). */
export declare const TDCT_TRACK_TIMES: 0;
export declare const TDCT_TRACK_VALUES: 1;
export declare const TDCT_TRACK_QUATERNIONS: 2;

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

/** tdct_tracks_info: the validated header of a keyed-track stream. */
export interface TdctTracksInfo {
  versionMajor: number;
  versionMinor: number;
  trackCount: number;
  /** Bytes of the whole stream (header and payload). */
  streamSize: number;
  /** Floats all tracks decode to. */
  valueCount: number;
  scratchSize: number;
}

/** tdct_track_info: one track's descriptor. */
export interface TdctTrackInfo {
  /** 0 key times, 1 values, 2 rotations (TDCT_TRACK_*). */
  kind: number;
  /** Times: 0 uniform, 1 delta, 2 raw; values: 0 constant, 1 DCT (see the spec). */
  coding: number;
  /** 1, or 3 for a CUBICSPLINE output (in-tangent, value, out-tangent per key). */
  groups: number;
  /** Floats per element: 1 for times, 4 for rotations, 3, or the morph target count. */
  componentCount: number;
  blockLength: number;
  keyCount: number;
  /** Quantisation step of a DCT-coded track, else 0. */
  step: number;
  /** Floats the track decodes to: keyCount * groups * componentCount. */
  valueCount: number;
}

export interface TdctTracksHeader {
  info: TdctTracksInfo;
  /** One entry per track, in stream order. */
  tracks: TdctTrackInfo[];
}

export interface TdctDecodedTracks extends TdctTracksHeader {
  /** values[i]: track i's valueCount floats, element-major (the glTF accessor's layout). */
  values: Float32Array[];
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
  /** tdct_stream_type(): TDCT_STREAM_MESH_MOTION or TDCT_STREAM_KEYED_TRACKS. Throws TdctError. */
  streamType(stream: Uint8Array | ArrayBuffer): number;
  /** Keyed-track stream: header and track descriptors (a prefix that holds them suffices). Throws TdctError. */
  readTracksInfo(stream: Uint8Array | ArrayBuffer): TdctTracksHeader;
  /** Keyed-track stream: decodes every track (the whole stream is needed). Throws TdctError. */
  decodeTracks(stream: Uint8Array | ArrayBuffer): TdctDecodedTracks;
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
