// JavaScript binding of the gltf-tdct runtime decoder (tdct_decoder.h) compiled to WebAssembly by build.sh.
// ES module; works in browsers, workers and Node.js. Errors are thrown as TdctError with the C result code.
//
//   import { createTdctDecoder } from './tdct_decoder.js';
//   const tdct = await createTdctDecoder();
//   const info = tdct.readInfo(streamBytes);
//   const frames = tdct.decode(streamBytes, basePositions);  // Float32Array, frame_count x vertex_count x 3
//   // Keyed animation tracks (stream type 1, tdct.streamType(bytes) === TDCT_STREAM_KEYED_TRACKS):
//   const { info, tracks, values } = tdct.decodeTracks(trackStreamBytes);  // values[i]: Float32Array of track i

export const TDCT_OK = 0;
export const TDCT_ERROR_INVALID_ARGUMENT = -1;
export const TDCT_ERROR_TRUNCATED = -2;
export const TDCT_ERROR_CORRUPT = -3;
export const TDCT_ERROR_UNSUPPORTED = -4;
export const TDCT_ERROR_BUFFER_TOO_SMALL = -5;
export const TDCT_ERROR_LIMITS = -6;

export const TDCT_STREAM_MESH_MOTION = 0;
export const TDCT_STREAM_KEYED_TRACKS = 1;
export const TDCT_TRACK_TIMES = 0;
export const TDCT_TRACK_VALUES = 1;
export const TDCT_TRACK_QUATERNIONS = 2;

export class TdctError extends Error {
  constructor(code, message) {
    super(message);
    this.name = 'TdctError';
    this.code = code;
  }
}

// wasm32 layouts of the C structs (checked at build time by wasm_abi_check.c).
const MAX_CHANNELS = 3;
const MAX_ALLOCATION = 0x7fffffff;  // wasm32 sizes; malloc would wrap larger numbers
const INFO_SIZE = 840;
const INFO_LAYER_END_BAND = 60;
const INFO_LAYER_END_OFFSET = 320;
const INFO_SCRATCH_SIZE = 832;
const CHANNEL_BUFFERS_SIZE = 24;
const OPTIONS_SIZE = 20;
const TRACKS_INFO_SIZE = 40;   // tdct_tracks_info: 3 x u32, padding, stream_size, value_count, scratch_size (u64)
const TRACK_INFO_SIZE = 40;    // tdct_track_info: 6 x u32, f32 step, padding, u64 value_count
const MAX_TRACKS = 1 << 14;    // the format's limit (tdct_track_format.h): bounds the descriptor array

async function loadModule(source) {
  if (source instanceof WebAssembly.Module) return source;
  if (source instanceof ArrayBuffer || ArrayBuffer.isView(source)) return WebAssembly.compile(source);
  const url = source ?? new URL('./tdct_decoder.wasm', import.meta.url);
  const isNode = typeof process !== 'undefined' && process.versions?.node;
  if (isNode && String(url).startsWith('file:')) {
    const { readFile } = await import('node:fs/promises');
    return WebAssembly.compile(await readFile(new URL(url)));
  }
  const response = fetch(url);
  if (WebAssembly.compileStreaming) return WebAssembly.compileStreaming(response);
  return WebAssembly.compile(await (await response).arrayBuffer());
}

// Returns the decoder. `source` (optional): the tdct_decoder.wasm bytes, a compiled WebAssembly.Module, or its
// URL; by default the file next to this script.
export async function createTdctDecoder(source) {
  const module = await loadModule(source);
  // The views over memory are re-created after every allocation, so growth needs no notification.
  const instance = await WebAssembly.instantiate(module, { env: { emscripten_notify_memory_growth() {} } });
  const wasm = instance.exports;
  wasm._initialize();

  const heap = () => wasm.memory.buffer;
  const resultString = (code) => {
    const bytes = new Uint8Array(heap());
    let end = wasm.tdct_result_string(code);
    const begin = end;
    while (bytes[end]) ++end;
    return new TextDecoder().decode(bytes.subarray(begin, end));
  };
  const check = (code, what) => {
    if (code !== TDCT_OK) throw new TdctError(code, `${what}: ${resultString(code)}`);
  };

  // Runs fn(allocate) and frees every block allocate() handed out, whatever happens.
  const withAllocations = (fn) => {
    const blocks = [];
    const allocate = (size) => {
      const p = size <= MAX_ALLOCATION ? wasm.malloc(Math.max(size, 1)) : 0;
      if (!p) throw new TdctError(TDCT_ERROR_LIMITS, `cannot allocate ${size} bytes of WebAssembly memory`);
      blocks.push(p);
      return p;
    };
    try {
      return fn(allocate);
    } finally {
      for (const p of blocks) wasm.free(p);
    }
  };
  const copyIn = (allocate, bytes) => {
    const p = allocate(bytes.byteLength);
    new Uint8Array(heap(), p, bytes.byteLength).set(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength));
    return p;
  };

  const readInfoAt = (streamPtr, streamSize, allocate) => {
    const infoPtr = allocate(INFO_SIZE);
    check(wasm.tdct_read_info(streamPtr, streamSize, infoPtr), 'tdct_read_info');
    const u32 = new Uint32Array(heap(), infoPtr, INFO_SIZE / 4);
    const f32 = new Float32Array(heap(), infoPtr, INFO_SIZE / 4);
    const view = new DataView(heap(), infoPtr, INFO_SIZE);
    const u64 = (offset) => Number(view.getBigUint64(offset, true));
    const channelCount = u32[6];
    const layerCount = u32[13];
    const info = {
      versionMajor: u32[0],
      versionMinor: u32[1],
      vertexCount: u32[2],
      frameCount: u32[3],
      blockLength: u32[4],
      clusterCount: u32[5],
      channelCount,
      channelType: Array.from(u32.subarray(7, 7 + channelCount)),
      channelStep: Array.from(f32.subarray(10, 10 + channelCount)),
      layerCount,
      layersAvailable: u32[14],
      layerEndBand: Array.from(u32.subarray(INFO_LAYER_END_BAND / 4, INFO_LAYER_END_BAND / 4 + layerCount)),
      layerEndOffset: Array.from({ length: layerCount }, (_, j) => u64(INFO_LAYER_END_OFFSET + 8 * j)),
      scratchSize: u64(INFO_SCRATCH_SIZE),
    };
    return info;
  };

  const u64At = (p) => Number(new DataView(heap(), p, 8).getBigUint64(0, true));

  // tdct_read_tracks_info and tdct_read_track_infos on a stream already in memory.
  const readTracksAt = (streamPtr, streamSize, allocate) => {
    const infoPtr = allocate(TRACKS_INFO_SIZE);
    check(wasm.tdct_read_tracks_info(streamPtr, streamSize, infoPtr), 'tdct_read_tracks_info');
    const u32 = new Uint32Array(heap(), infoPtr, 3);
    const info = {
      versionMajor: u32[0],
      versionMinor: u32[1],
      trackCount: u32[2],
      streamSize: u64At(infoPtr + 16),
      valueCount: u64At(infoPtr + 24),
      scratchSize: u64At(infoPtr + 32),
    };
    // The decoder bounds the count already; checked again so that a wrapper/decoder mismatch cannot make the
    // array below huge.
    if (info.trackCount < 1 || info.trackCount > MAX_TRACKS)
      throw new TdctError(TDCT_ERROR_LIMITS, `tdct_read_tracks_info: ${info.trackCount} tracks`);
    const infosPtr = allocate(TRACK_INFO_SIZE * info.trackCount);
    check(wasm.tdct_read_track_infos(streamPtr, streamSize, infosPtr, info.trackCount), 'tdct_read_track_infos');
    const tracks = [];
    for (let i = 0; i < info.trackCount; ++i) {
      const p = infosPtr + TRACK_INFO_SIZE * i;
      const t32 = new Uint32Array(heap(), p, 6);
      tracks.push({
        kind: t32[0],
        coding: t32[1],
        groups: t32[2],
        componentCount: t32[3],
        blockLength: t32[4],
        keyCount: t32[5],
        step: new Float32Array(heap(), p + 24, 1)[0],
        valueCount: u64At(p + 32),
      });
    }
    return { info, tracks };
  };

  const asBytes = (stream) => {
    if (!ArrayBuffer.isView(stream) && !(stream instanceof ArrayBuffer))
      throw new TdctError(TDCT_ERROR_INVALID_ARGUMENT, 'the stream must be a Uint8Array or an ArrayBuffer');
    return stream instanceof ArrayBuffer ? new Uint8Array(stream) : stream;
  };

  return {
    // Parses and validates the header (any prefix that holds it). Layer sizes and offsets are Numbers.
    readInfo(stream) {
      const bytes = asBytes(stream);
      return withAllocations((allocate) => readInfoAt(copyIn(allocate, bytes), bytes.byteLength, allocate));
    },

    // Decodes frames [firstFrame, firstFrame + frameCount) of every channel. `base` is the frame-0 values,
    // vertex_count x 3 floats: one Float32Array for a single-channel stream (the result is one Float32Array,
    // frames x vertices x 3), or an array with one per channel (the result is an array too).
    // options: { firstFrame = 0, frameCount = 0 (all), maxLayers = 0 (all complete), outputDeltas = false,
    //            vertexCount = 0 (all; else only the first vertexCount vertices, in the base and the output) }.
    decode(stream, base, options = {}) {
      const bytes = asBytes(stream);
      const bases = Array.isArray(base) ? base : [base];
      return withAllocations((allocate) => {
        const streamPtr = copyIn(allocate, bytes);
        const info = readInfoAt(streamPtr, bytes.byteLength, allocate);
        if (bases.length !== info.channelCount || bases.length > MAX_CHANNELS)
          throw new TdctError(TDCT_ERROR_INVALID_ARGUMENT,
                              `the stream has ${info.channelCount} channels, ${bases.length} bases given`);
        const firstFrame = options.firstFrame ?? 0;
        const frameCount = options.frameCount || Math.max(info.frameCount - firstFrame, 0);
        const vertexCount = options.vertexCount || info.vertexCount;
        const values = vertexCount * 3;
        const outputBytes = values * frameCount * 4;
        const channelsPtr = allocate(CHANNEL_BUFFERS_SIZE * bases.length);
        const outputs = [];
        bases.forEach((b, c) => {
          if (!(b instanceof Float32Array) || b.length < values)
            throw new TdctError(TDCT_ERROR_INVALID_ARGUMENT,
                                `base ${c} must be a Float32Array of at least ${values} floats`);
          const basePtr = copyIn(allocate, b.subarray(0, values));
          const outputPtr = allocate(outputBytes);
          outputs.push(outputPtr);
          // base, base_stride (0: packed), output, output_size, vertex and frame strides (0: packed)
          new Uint32Array(heap(), channelsPtr + CHANNEL_BUFFERS_SIZE * c, 6).set([basePtr, 0, outputPtr, outputBytes, 0, 0]);
        });
        const optionsPtr = allocate(OPTIONS_SIZE);
        new Uint32Array(heap(), optionsPtr, 5)
          .set([firstFrame, frameCount, options.maxLayers ?? 0, options.outputDeltas ? 1 : 0, options.vertexCount ?? 0]);
        // The smallest scratch for this call: with every frame requested the coefficients are kept in the
        // output buffers themselves, so the scratch is O(V) instead of the size of the output.
        const sizePtr = allocate(8);
        check(wasm.tdct_decode_scratch_size(streamPtr, bytes.byteLength, optionsPtr, channelsPtr, bases.length, 1,
                                            sizePtr), 'tdct_decode_scratch_size');
        const scratchSize = Number(new DataView(heap()).getBigUint64(sizePtr, true));
        const scratchPtr = allocate(scratchSize);
        check(wasm.tdct_decode(streamPtr, bytes.byteLength, optionsPtr, channelsPtr, bases.length, scratchPtr,
                               scratchSize), 'tdct_decode');
        const results = outputs.map((p) => new Float32Array(heap().slice(p, p + outputBytes)));
        return Array.isArray(base) ? results : results[0];
      });
    },

    // The stream type (TDCT_STREAM_MESH_MOTION or TDCT_STREAM_KEYED_TRACKS) of a stream of a known version.
    // Needs only the first 8 bytes. Throws TdctError.
    streamType(stream) {
      const bytes = asBytes(stream);
      const head = bytes.subarray(0, Math.min(bytes.byteLength, 8));
      return withAllocations((allocate) => {
        const type = wasm.tdct_stream_type(copyIn(allocate, head), bytes.byteLength < 8 ? bytes.byteLength : 8);
        if (type < 0) throw new TdctError(type, `tdct_stream_type: ${resultString(type)}`);
        return type;
      });
    },

    // Keyed-track stream: parses and validates the header and the track descriptors (a prefix that holds them
    // is enough). Returns { info: tdct_tracks_info, tracks: one tdct_track_info per track }; sizes are Numbers.
    readTracksInfo(stream) {
      const bytes = asBytes(stream);
      return withAllocations((allocate) => readTracksAt(copyIn(allocate, bytes), bytes.byteLength, allocate));
    },

    // Keyed-track stream: decodes every track. Returns { info, tracks, values }, values[i] being track i's
    // tracks[i].valueCount floats (element-major, as the glTF accessor it replaces stores them). The whole stream
    // is needed (one CRC); a truncated one throws TDCT_ERROR_TRUNCATED.
    decodeTracks(stream) {
      const bytes = asBytes(stream);
      return withAllocations((allocate) => {
        const streamPtr = copyIn(allocate, bytes);
        const { info, tracks } = readTracksAt(streamPtr, bytes.byteLength, allocate);
        const count = info.trackCount;
        // float* outputs[count] and size_t output_sizes[count]: 32-bit words in wasm32.
        const outputsPtr = allocate(4 * count);
        const sizesPtr = allocate(4 * count);
        const outputs = tracks.map((t) => {
          const size = t.valueCount * 4;
          const p = allocate(size);  // throws for sizes wasm32 cannot hold
          return [p, size];
        });
        new Uint32Array(heap(), outputsPtr, count).set(outputs.map(([p]) => p));
        new Uint32Array(heap(), sizesPtr, count).set(outputs.map(([, size]) => size));
        const scratchPtr = allocate(info.scratchSize);
        check(wasm.tdct_decode_tracks(streamPtr, bytes.byteLength, outputsPtr, sizesPtr, count, scratchPtr,
                                      info.scratchSize), 'tdct_decode_tracks');
        const values = outputs.map(([p, size]) => new Float32Array(heap().slice(p, p + size)));
        return { info, tracks, values };
      });
    },

    resultString,
  };
}
