// gltf-tdct/decoder (src/web/decoder.js, the wasm embedded) under node:test: the golden streams decode bit-exactly
// as the native decoder does, truncated and corrupt streams of both types throw TdctError with the right code, and
// the module also works inside a worker thread.
//   node --test tests/web/node/decoder.test.mjs
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { test } from 'node:test';
import { Worker } from 'node:worker_threads';
import {
  TDCTDecoder, ready, createTdctDecoder, TdctError, TDCT_ERROR_TRUNCATED, TDCT_ERROR_CORRUPT,
  TDCT_ERROR_UNSUPPORTED, TDCT_STREAM_KEYED_TRACKS, TDCT_STREAM_MESH_MOTION,
} from '../../../src/web/decoder.js';

const root = new URL('../../../', import.meta.url);
const read = (path) => new Uint8Array(readFileSync(new URL(path, root)));
const stream = read('tests/codec/golden/golden_v1_0_grid.tdct');
const expected = read('tests/codec/golden/golden_v1_0_grid.f32');
const tracksStream = read('tests/codec/golden/golden_v1_0_tracks.tdct');
const tracksExpected = read('tests/codec/golden/golden_v1_0_tracks.f32');

// Frame 0 of the golden sequence (tests/codec/test_stream_safety.cpp): vertex y * 6 + x at (x / 5, y / 5, 0).
const base = new Float32Array(36 * 3);
for (let y = 0; y < 6; ++y)
  for (let x = 0; x < 6; ++x) base.set([Math.fround(x / 5), Math.fround(y / 5), 0], 3 * (y * 6 + x));

const bytesOf = (f32) => new Uint8Array(f32.buffer, f32.byteOffset, f32.byteLength);
const throwsCode = (fn, code, what) =>
  assert.throws(fn, (e) => e instanceof TdctError && (code === undefined || e.code === code), what);

await ready;

test('ready fills the shared TDCTDecoder', () => {
  assert.equal(TDCTDecoder.supported, true);
  assert.equal(TDCTDecoder.ready, ready);
  for (const m of ['readInfo', 'decode', 'streamType', 'readTracksInfo', 'decodeTracks', 'resultString'])
    assert.equal(typeof TDCTDecoder[m], 'function', m);
});

test('the golden mesh stream decodes bit-exactly', () => {
  const info = TDCTDecoder.readInfo(stream);
  assert.equal(info.vertexCount, 36);
  assert.equal(info.frameCount, 9);
  assert.deepEqual(bytesOf(TDCTDecoder.decode(stream, base)), expected);
});

test('morph-target deltas of frames 1.. are value - base', () => {
  const deltas = TDCTDecoder.decode(stream, base, { firstFrame: 1, outputDeltas: true });
  const all = new Float32Array(expected.buffer.slice(expected.byteOffset, expected.byteOffset + expected.byteLength));
  assert.equal(deltas.length, 8 * 108);
  const want = new Float32Array(8 * 108);
  for (let i = 0; i < want.length; ++i) want[i] = all[108 + i] - base[i % 108];
  assert.deepEqual(bytesOf(deltas), bytesOf(want));
});

test('every layer prefix decodes, and the full one equals the whole stream', () => {
  const info = TDCTDecoder.readInfo(stream);
  assert.ok(info.layerCount >= 2);
  let previous;
  for (let j = 0; j < info.layerCount; ++j) {
    const prefix = stream.subarray(0, info.layerEndOffset[j]);
    assert.equal(TDCTDecoder.readInfo(prefix).layersAvailable, j + 1);
    const out = TDCTDecoder.decode(prefix, base);
    assert.deepEqual(bytesOf(out), bytesOf(TDCTDecoder.decode(stream, base, { maxLayers: j + 1 })));
    previous = out;
  }
  assert.deepEqual(bytesOf(previous), expected);
});

test('the golden track stream decodes bit-exactly', () => {
  assert.equal(TDCTDecoder.streamType(tracksStream), TDCT_STREAM_KEYED_TRACKS);
  assert.equal(TDCTDecoder.streamType(stream), TDCT_STREAM_MESH_MOTION);
  const { values } = TDCTDecoder.decodeTracks(tracksStream);
  const all = new Uint8Array(tracksExpected.length);
  let at = 0;
  for (const v of values) {
    all.set(bytesOf(v), at);
    at += v.byteLength;
  }
  assert.equal(at, all.length);
  assert.deepEqual(all, tracksExpected);
});

test('truncated streams throw TDCT_ERROR_TRUNCATED', () => {
  const info = TDCTDecoder.readInfo(stream);
  throwsCode(() => TDCTDecoder.readInfo(stream.subarray(0, 20)), TDCT_ERROR_TRUNCATED);
  throwsCode(() => TDCTDecoder.decode(stream.subarray(0, info.layerEndOffset[0] - 1), base), TDCT_ERROR_TRUNCATED);
  throwsCode(() => TDCTDecoder.decodeTracks(tracksStream.subarray(0, tracksStream.length - 1)), TDCT_ERROR_TRUNCATED);
  throwsCode(() => TDCTDecoder.streamType(stream.subarray(0, 5)), TDCT_ERROR_TRUNCATED);
});

test('corrupt streams throw TDCT_ERROR_CORRUPT or UNSUPPORTED', () => {
  const badLayer = stream.slice();
  badLayer[badLayer.length - 3] ^= 0x40;
  throwsCode(() => TDCTDecoder.decode(badLayer, base), TDCT_ERROR_CORRUPT);
  const badTracks = tracksStream.slice();
  badTracks[badTracks.length - 5] ^= 0x40;
  throwsCode(() => TDCTDecoder.decodeTracks(badTracks), TDCT_ERROR_CORRUPT);
  const badMagic = stream.slice();
  badMagic[0] = 0;
  throwsCode(() => TDCTDecoder.readInfo(badMagic), TDCT_ERROR_UNSUPPORTED);
  throwsCode(() => TDCTDecoder.decode(stream, base.subarray(0, 9)), undefined, 'a short base');
});

test('every tests/fuzz/must_fail stream is rejected', () => {
  const dir = new URL('tests/fuzz/must_fail/', root);
  const files = readdirSync(dir).filter((f) => f.endsWith('.tdct'));
  assert.ok(files.length > 0);
  for (const f of files) {
    const bytes = new Uint8Array(readFileSync(new URL(f, dir)));
    throwsCode(() => {
      if (TDCTDecoder.streamType(bytes) === TDCT_STREAM_KEYED_TRACKS) return TDCTDecoder.decodeTracks(bytes);
      const info = TDCTDecoder.readInfo(bytes);
      return TDCTDecoder.decode(bytes, new Float32Array(info.vertexCount * 3));
    }, undefined, f);
  }
});

test('createTdctDecoder() makes an independent instance from the embedded wasm', async () => {
  const other = await createTdctDecoder();
  assert.notEqual(other.decode, TDCTDecoder.decode);
  assert.deepEqual(bytesOf(other.decode(stream, base)), expected);
});

test('the module works in a worker thread', async () => {
  const url = new URL('../../../src/web/decoder.js', import.meta.url).href;
  const worker = new Worker(
    `const { parentPort, workerData } = require('node:worker_threads');
     import(workerData.url).then(async ({ TDCTDecoder }) => {
       await TDCTDecoder.ready;
       const out = TDCTDecoder.decode(workerData.stream, workerData.base);
       parentPort.postMessage(out);
     }, (e) => parentPort.postMessage(String(e)));`,
    { eval: true, workerData: { url, stream, base } });
  const result = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error('worker timed out')), 20000);
    worker.once('message', (m) => { clearTimeout(timer); resolve(m); });
    worker.once('error', (e) => { clearTimeout(timer); reject(e); });
  });
  await worker.terminate();
  assert.ok(result instanceof Float32Array, String(result));
  assert.deepEqual(bytesOf(result), expected);
});
