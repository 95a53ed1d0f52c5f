// The WebAssembly decoder through its JavaScript wrapper: the golden v1.0 stream decodes bit-exactly like the
// native build, so does the golden keyed-track stream (decodeTracks), and truncated, corrupt and must_fail
// streams (of either stream type) raise TdctError.
// Usage: node test_wasm.mjs WASM_DIR REPO_ROOT   (WASM_DIR: the output of src/decoder/wasm/build.sh)
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [wasmDir, root] = process.argv.slice(2).map((p) => resolve(p));
const { createTdctDecoder, TdctError, TDCT_ERROR_TRUNCATED, TDCT_ERROR_CORRUPT, TDCT_ERROR_UNSUPPORTED,
        TDCT_STREAM_MESH_MOTION, TDCT_STREAM_KEYED_TRACKS, TDCT_TRACK_TIMES, TDCT_TRACK_QUATERNIONS } =
  await import(pathToFileURL(join(wasmDir, 'tdct_decoder.js')).href);
const golden = join(root, 'tests/codec/golden');
const stream = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_grid.tdct')));
const expectedBytes = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_grid.f32')));
const expected = new Float32Array(expectedBytes.buffer, expectedBytes.byteOffset, expectedBytes.byteLength / 4);
// The golden keyed-track stream (tests/codec/test_tracks.cpp, golden_tracks()) and its decoded floats, all
// tracks concatenated in track order.
const tracksStream = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_tracks.tdct')));
const tracksExpected = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_tracks.f32')));

// Frame 0 of golden_sequence() (tests/codec/test_stream_safety.cpp): vertex y * 6 + x at (x / 5, y / 5, 0).
// Math.fround of the double quotient is the correctly rounded float quotient, as in C.
const base = new Float32Array(36 * 3);
for (let y = 0; y < 6; ++y)
  for (let x = 0; x < 6; ++x) base.set([Math.fround(x / 5), Math.fround(y / 5), 0], 3 * (y * 6 + x));

const tests = [];
const test = (name, fn) => tests.push([name, fn]);
// The instance's exports (malloc, free, memory) for the leak check: captured from WebAssembly.instantiate.
let wasm;
const instantiate = WebAssembly.instantiate;
WebAssembly.instantiate = async (...args) => {
  const instance = await instantiate(...args);
  wasm = instance.exports;
  return instance;
};
const tdct = await createTdctDecoder();
WebAssembly.instantiate = instantiate;

const throwsCode = (fn, code, what = '') =>
  assert.throws(fn, (e) => e instanceof TdctError && (code === undefined || e.code === code),
                `${what}: expected TdctError ${code ?? ''}`);

test('readInfo describes the golden stream', () => {
  const info = tdct.readInfo(stream);
  assert.equal(info.versionMajor, 1);
  assert.equal(info.vertexCount, 36);
  assert.equal(info.frameCount, 9);
  assert.equal(info.channelCount, 1);
  assert.equal(info.layersAvailable, info.layerCount);
  assert.equal(info.layerEndOffset.at(-1), stream.length);
  assert.ok(info.scratchSize > 0);
});

test('the golden stream decodes bit-exactly', () => {
  const out = tdct.decode(stream, base);
  assert.equal(out.byteLength, expectedBytes.byteLength);
  assert.deepEqual(new Uint8Array(out.buffer), expectedBytes);
});

test('a frame range as morph-target deltas', () => {
  const out = tdct.decode(stream, [base], { firstFrame: 2, frameCount: 3, outputDeltas: true });
  assert.equal(out.length, 1);
  const want = new Float32Array(3 * 108);
  for (let i = 0; i < want.length; ++i) want[i] = expected[2 * 108 + i] - base[i % 108];
  assert.deepEqual(new Uint8Array(out[0].buffer), new Uint8Array(want.buffer));
});

test('a vertex prefix (level of detail) is the same prefix of every frame', () => {
  const out = tdct.decode(stream, base.subarray(0, 20 * 3), { vertexCount: 20 });
  assert.equal(out.length, 9 * 20 * 3);
  for (let f = 0; f < 9; ++f)
    assert.deepEqual(new Uint8Array(out.buffer, f * 240, 240), expectedBytes.subarray(f * 432, f * 432 + 240));
  throwsCode(() => tdct.decode(stream, base, { vertexCount: 37 }));
});

test('layer 0 alone gives a coarser animation of the same size', () => {
  const out = tdct.decode(stream, base, { maxLayers: 1 });
  assert.equal(out.length, expected.length);
});

test('a truncated stream is an error', () => {
  const info = tdct.readInfo(stream);
  throwsCode(() => tdct.readInfo(stream.subarray(0, 20)), TDCT_ERROR_TRUNCATED);
  throwsCode(() => tdct.decode(stream.subarray(0, info.layerEndOffset[0] - 1), base), TDCT_ERROR_TRUNCATED);
});

test('a corrupt layer is an error', () => {
  const bad = stream.slice();
  bad[bad.length - 3] ^= 0x40;
  throwsCode(() => tdct.decode(bad, base, { maxLayers: 0 }), TDCT_ERROR_CORRUPT);
});

test('bad arguments are errors, not crashes', () => {
  throwsCode(() => tdct.decode(stream, base.subarray(0, 10)));
  throwsCode(() => tdct.decode(stream, [base, base]));
  throwsCode(() => tdct.decode(stream, base, { firstFrame: 9 }));
});

test('streamType tells the two stream types apart', () => {
  assert.equal(tdct.streamType(stream), TDCT_STREAM_MESH_MOTION);
  assert.equal(tdct.streamType(tracksStream), TDCT_STREAM_KEYED_TRACKS);
  throwsCode(() => tdct.streamType(tracksStream.subarray(0, 7)), TDCT_ERROR_TRUNCATED);
  throwsCode(() => tdct.streamType(new Uint8Array(8)), TDCT_ERROR_UNSUPPORTED);
  throwsCode(() => tdct.readInfo(tracksStream), TDCT_ERROR_UNSUPPORTED);  // not a mesh motion stream
  throwsCode(() => tdct.readTracksInfo(stream), TDCT_ERROR_UNSUPPORTED);
});

test('readTracksInfo describes the golden track stream', () => {
  const { info, tracks } = tdct.readTracksInfo(tracksStream);
  assert.equal(info.versionMajor, 1);
  assert.equal(info.trackCount, 6);
  assert.equal(info.streamSize, tracksStream.length);
  assert.equal(info.valueCount * 4, tracksExpected.length);
  assert.ok(info.scratchSize > 0);
  assert.equal(tracks.length, 6);
  assert.deepEqual(tracks.map((t) => t.kind), [TDCT_TRACK_TIMES, TDCT_TRACK_TIMES, 1, TDCT_TRACK_QUATERNIONS, 1, 1]);
  assert.deepEqual(tracks.map((t) => t.componentCount), [1, 1, 3, 4, 3, 3]);
  assert.ok(tracks.every((t) => t.keyCount === 70 && t.groups === 1));
  assert.ok(tracks.every((t) => t.valueCount === t.keyCount * t.groups * t.componentCount));
  assert.ok(tracks[2].step > 0 && tracks[2].step <= 1e-3);
  assert.equal(tracks[0].step, 0);
});

test('the golden track stream decodes bit-exactly', () => {
  const { info, tracks, values } = tdct.decodeTracks(tracksStream);
  assert.equal(values.length, info.trackCount);
  const all = new Uint8Array(info.valueCount * 4);
  let at = 0;
  values.forEach((v, i) => {
    assert.ok(v instanceof Float32Array);
    assert.equal(v.length, tracks[i].valueCount);
    all.set(new Uint8Array(v.buffer, v.byteOffset, v.byteLength), at);
    at += v.byteLength;
  });
  assert.equal(at, tracksExpected.length);
  assert.deepEqual(all, tracksExpected);
});

test('a truncated or corrupt track stream is an error', () => {
  throwsCode(() => tdct.readTracksInfo(tracksStream.subarray(0, 20)), TDCT_ERROR_TRUNCATED);
  throwsCode(() => tdct.decodeTracks(tracksStream.subarray(0, 20)), TDCT_ERROR_TRUNCATED);
  // The descriptors are there (readTracksInfo works on the prefix), the track data is not.
  const prefix = tracksStream.subarray(0, tracksStream.length - 1);
  assert.equal(tdct.readTracksInfo(prefix).info.trackCount, 6);
  throwsCode(() => tdct.decodeTracks(prefix), TDCT_ERROR_TRUNCATED);
  const bad = tracksStream.slice();
  bad[bad.length - 5] ^= 0x40;
  throwsCode(() => tdct.decodeTracks(bad), TDCT_ERROR_CORRUPT);
});

test('every tests/fuzz/must_fail stream is rejected', () => {
  const dir = join(root, 'tests/fuzz/must_fail');
  const files = readdirSync(dir).filter((f) => f.endsWith('.tdct'));
  assert.ok(files.length > 0);
  for (const f of files) {
    const bytes = new Uint8Array(readFileSync(join(dir, f)));
    throwsCode(() => {
      if (tdct.streamType(bytes) === TDCT_STREAM_KEYED_TRACKS) {
        tdct.decodeTracks(bytes);
      } else {
        const info = tdct.readInfo(bytes);
        tdct.decode(bytes, new Float32Array(info.vertexCount * 3));
      }
    }, undefined, f);
  }
});

test('memory is returned after decodes and errors', () => {
  // A block allocated after 200 decodes and 200 rejected streams sits where it sat before them (a leak of any
  // block the wrapper allocates would move it), and the heap has not grown.
  const probe = () => {
    const p = wasm.malloc(64);
    wasm.free(p);
    return p;
  };
  tdct.decodeTracks(tracksStream);
  const before = probe(), heapBefore = wasm.memory.buffer.byteLength;
  for (let i = 0; i < 200; ++i) {
    tdct.decodeTracks(tracksStream);
    throwsCode(() => tdct.decodeTracks(tracksStream.subarray(0, tracksStream.length - 1)), TDCT_ERROR_TRUNCATED);
    throwsCode(() => tdct.readTracksInfo(tracksStream.subarray(0, 30)), TDCT_ERROR_TRUNCATED);
    tdct.decode(stream, base);
  }
  assert.equal(probe(), before);
  assert.equal(wasm.memory.buffer.byteLength, heapBefore);
});

let failures = 0;
for (const [name, fn] of tests) {
  try {
    fn();
    console.log(`ok   ${name}`);
  } catch (e) {
    ++failures;
    console.log(`FAIL ${name}\n${e.stack}`);
  }
}
console.log(`${tests.length - failures}/${tests.length} passed`);
process.exit(failures ? 1 : 0);
