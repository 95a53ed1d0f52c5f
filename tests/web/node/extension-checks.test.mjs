// The extension checks of src/web/tdct_gltf.js (shared by the three.js plugin and the glTF-Transform extension):
// a file whose EXT_tdct_compression objects break the spec's rules is rejected with a TDCTLoadError that names the
// object, as `gltf-tdct decompress` rejects it. Files are made with the converter (env TDCT_CONVERTER).
//   TDCT_CONVERTER=build/converter/gltf-tdct node --test tests/web/node/extension-checks.test.mjs
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { TDCTDecoder } from '../../../src/web/decoder.js';
import {
  TDCTLoadError, compressedPrimitives, decodeAnimationTracks, primitiveLevels, readPrimitiveStream,
} from '../../../src/web/tdct_gltf.js';

const root = fileURLToPath(new URL('../../../', import.meta.url));
const converter = process.env.TDCT_CONVERTER ?? join(root, 'build/converter/gltf-tdct');
assert.ok(existsSync(converter), `${converter} is missing: build the converter (or set TDCT_CONVERTER)`);
const work = mkdtempSync(join(tmpdir(), 'tdct-checks-'));
after(() => rmSync(work, { recursive: true, force: true }));
await TDCTDecoder.ready;

// A compressed GLB: its JSON and a function returning a bufferView's bytes.
function compressed(name, options) {
  const out = join(work, `${name}.glb`);
  execFileSync(converter, ['compress', join(root, 'gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf'), out,
                           '--quiet', ...options]);
  const bytes = readFileSync(out);
  const jsonLength = bytes.readUInt32LE(12);
  const json = JSON.parse(bytes.subarray(20, 20 + jsonLength));
  const bin = 20 + jsonLength + 8;
  const view = (i) => new Uint8Array(bytes.buffer, bytes.byteOffset + bin + (json.bufferViews[i].byteOffset ?? 0),
                                     json.bufferViews[i].byteLength);
  return { json, view };
}
const plain = compressed('default', []);
const lod = compressed('lod', ['--lod', '3']);
const rejects = (fn, pattern) => assert.throws(fn, (e) => e instanceof TDCTLoadError && pattern.test(e.message),
                                               `expected a TDCTLoadError matching ${pattern}`);
const copy = (x) => structuredClone(x);

test('a valid primitive and its animation pass the checks', () => {
  const [c] = compressedPrimitives(plain.json);
  const read = readPrimitiveStream(c.where, c.def, c.ext, plain.view(c.ext.bufferView));
  assert.equal(read.info.frameCount, c.def.targets.length + 1);
  const a = plain.json.animations.findIndex((x) => x.extensions?.EXT_tdct_compression);
  const values = decodeAnimationTracks(plain.json, a, plain.view(plain.json.animations[a].extensions.EXT_tdct_compression.bufferView));
  assert.ok(values.size > 0);
});

test('primitive: frameTargets, channels and target count must match the stream', () => {
  const [c] = compressedPrimitives(plain.json);
  const stream = plain.view(c.ext.bufferView);
  const ext = copy(c.ext);
  ext.frameTargets = ext.frameTargets.map(() => 0);
  if (ext.frameTargets.length > 1) rejects(() => readPrimitiveStream(c.where, c.def, ext, stream), /meshes\[0\]\.primitives\[0\]: frameTargets is not a permutation/);
  rejects(() => readPrimitiveStream(c.where, c.def, { ...c.ext, channels: ['TANGENT', ...c.ext.channels.slice(1)] }, stream),
          /channel TANGENT does not match the stream/);
  rejects(() => readPrimitiveStream(c.where, { ...c.def, targets: c.def.targets.slice(1) }, c.ext, stream),
          /channels\/frameTargets do not match the stream/);
  rejects(() => readPrimitiveStream(c.where, c.def, c.ext, stream.subarray(0, 12)), /stream: tdct_read_info: .*truncated/i);
});

test('levels of detail: the level order needs lod, and vertexCounts must match the levels', () => {
  const [c] = compressedPrimitives(lod.json);
  const stream = lod.view(c.ext.bufferView);
  const read = readPrimitiveStream(c.where, c.def, c.ext, stream);
  assert.equal(read.levelOrder, true, 'a Draco + lod stream is in level order');
  const indices = (l) => {
    const acc = lod.json.accessors[c.ext.lod.indices[l]];
    const bv = lod.view(acc.bufferView);
    const Type = acc.componentType === 5125 ? Uint32Array : Uint16Array;
    return new Type(bv.buffer.slice(bv.byteOffset + (acc.byteOffset ?? 0), bv.byteOffset + (acc.byteOffset ?? 0) + acc.count * Type.BYTES_PER_ELEMENT));
  };
  const V = read.info.vertexCount, n = lod.json.accessors.length;
  const levels = primitiveLevels(c.where, c.def, c.ext, V, true, n, indices);
  assert.deepEqual(levels.vertexCounts, c.ext.lod.vertexCounts);
  assert.equal(new Set(levels.order).size, V);
  const noLod = copy(c.ext);
  delete noLod.lod;
  rejects(() => primitiveLevels(c.where, c.def, noLod, V, true, n, indices), /a level-order stream without lod/);
  const counts = copy(c.ext);
  counts.lod.vertexCounts[0] += 1;
  rejects(() => primitiveLevels(c.where, c.def, counts, V, true, n, indices), /vertexCounts do not match/);
  const finest = copy(c.ext);
  finest.lod.indices[finest.lod.indices.length - 1] = finest.lod.indices[0];
  rejects(() => primitiveLevels(c.where, c.def, finest, V, true, n, indices), /the finest level is not the whole primitive/);
});

test('animation: listed accessors must be this animation\'s sampler data, once, without data of their own', () => {
  const a = plain.json.animations.findIndex((x) => x.extensions?.EXT_tdct_compression);
  const ext = plain.json.animations[a].extensions.EXT_tdct_compression;
  const stream = plain.view(ext.bufferView);
  const mutate = (fn) => { const json = copy(plain.json); fn(json, json.animations[a].extensions.EXT_tdct_compression); return json; };
  const where = new RegExp(`animations\\[${a}\\]`);
  rejects(() => decodeAnimationTracks(mutate((j, e) => { e.accessors = [...e.accessors, e.accessors[0]]; }), a, stream), /holds \d+ tracks, the extension lists/);
  if (ext.accessors.length > 1)
    rejects(() => decodeAnimationTracks(mutate((j, e) => { e.accessors[1] = e.accessors[0]; }), a, stream), /is listed twice/);
  rejects(() => decodeAnimationTracks(mutate((j, e) => { j.accessors[e.accessors[0]].bufferView = 0; }), a, stream), /has data of its own/);
  rejects(() => decodeAnimationTracks(mutate((j, e) => { j.meshes[0].primitives[0].attributes.TEXCOORD_5 = e.accessors[0]; }), a, stream),
          /is not a sampler input or output of this animation alone/);
  rejects(() => decodeAnimationTracks(mutate((j, e) => { j.accessors[e.accessors[0]].count += 1; }), a, stream), /track 0 has \d+ values, accessor \d+ needs/);
  rejects(() => decodeAnimationTracks(mutate((j, e) => { e.accessors[0] = j.accessors.length; }), a, stream), /accessor index out of range/);
  const damaged = stream.slice();
  damaged[damaged.length - 2] ^= 0x11;
  rejects(() => decodeAnimationTracks(plain.json, a, damaged), where);
});
