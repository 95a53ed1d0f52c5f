// The WebAssembly decoder through its JavaScript wrapper: the golden v1.0 stream decodes bit-exactly like the
// native build, and truncated, corrupt and must_fail streams raise TdctError.
// Usage: node test_wasm.mjs WASM_DIR REPO_ROOT   (WASM_DIR: the output of src/decoder/wasm/build.sh)
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [wasmDir, root] = process.argv.slice(2).map((p) => resolve(p));
const { createTdctDecoder, TdctError, TDCT_ERROR_TRUNCATED, TDCT_ERROR_CORRUPT } =
  await import(pathToFileURL(join(wasmDir, 'tdct_decoder.js')).href);
const golden = join(root, 'tests/codec/golden');
const stream = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_grid.tdct')));
const expectedBytes = new Uint8Array(readFileSync(join(golden, 'golden_v1_0_grid.f32')));
const expected = new Float32Array(expectedBytes.buffer, expectedBytes.byteOffset, expectedBytes.byteLength / 4);

// Frame 0 of golden_sequence() (tests/codec/test_stream_safety.cpp): vertex y * 6 + x at (x / 5, y / 5, 0).
// Math.fround of the double quotient is the correctly rounded float quotient, as in C.
const base = new Float32Array(36 * 3);
for (let y = 0; y < 6; ++y)
  for (let x = 0; x < 6; ++x) base.set([Math.fround(x / 5), Math.fround(y / 5), 0], 3 * (y * 6 + x));

const tests = [];
const test = (name, fn) => tests.push([name, fn]);
const tdct = await createTdctDecoder();

const throwsCode = (fn, code) =>
  assert.throws(fn, (e) => e instanceof TdctError && (code === undefined || e.code === code), `expected TdctError ${code ?? ''}`);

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

test('every tests/fuzz/must_fail stream is rejected', () => {
  const dir = join(root, 'tests/fuzz/must_fail');
  const files = readdirSync(dir).filter((f) => f.endsWith('.tdct'));
  assert.ok(files.length > 0);
  for (const f of files) {
    const bytes = new Uint8Array(readFileSync(join(dir, f)));
    throwsCode(() => {
      const info = tdct.readInfo(bytes);
      tdct.decode(bytes, new Float32Array(info.vertexCount * 3));
    });
  }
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
