// The conformance vectors of extension_spec/conformance/ read by the web package: NodeIO with EXTTdctCompression
// (the WebAssembly decoder) and KHRDracoMeshCompression (draco3dgltf, Google's JavaScript/WebAssembly Draco decoder,
// not the libdraco the converter links) gives every accessor of the manifest's `decoded` list its hash: the
// decoded targets and sampler data, and the Draco-decoded bases, which checks the spec's Base values rule on a
// second Draco decoder. (Prefixes and single levels are checked by ctest conformance_vectors.)
//   node --test tests/web/node/conformance.test.mjs
import assert from 'node:assert/strict';
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('../../../', import.meta.url));
const require = createRequire(join(root, 'src/web/package.json'));
const { NodeIO } = await import(require.resolve('@gltf-transform/core'));
const { KHRDracoMeshCompression, KHRMeshQuantization } = await import(require.resolve('@gltf-transform/extensions'));
const draco3d = require('draco3dgltf');
const { EXTTdctCompression } = await import('../../../src/web/gltf-transform.js');

await EXTTdctCompression.ready;
const silent = { debug() {}, info() {}, warn() {}, error: console.error };
const io = new NodeIO().setLogger(silent).registerExtensions([KHRDracoMeshCompression, KHRMeshQuantization, EXTTdctCompression])
  .registerDependencies({ 'draco3d.decoder': await draco3d.createDecoderModule() });

const conformance = join(root, 'extension_spec/conformance');
const manifest = JSON.parse(readFileSync(join(conformance, 'manifest.json'), 'utf8'));

// glTF 2.0 section 3.11 in binary32, as the spec's Base values section says (Math.fround of the binary64 quotient
// is the correctly rounded binary32 quotient).
const NORMALISED = { Int8Array: [127, true], Uint8Array: [255, false], Int16Array: [32767, true], Uint16Array: [65535, false] };
function floats(accessor) {
  const array = accessor.getArray();
  if (array instanceof Float32Array) return array;
  const [max, signed] = NORMALISED[array.constructor.name];
  assert.ok(accessor.getNormalized(), 'an integer accessor that is not normalised');
  return Float32Array.from(array, (q) => (signed ? Math.max(Math.fround(q / max), -1) : Math.fround(q / max)));
}
const sha256 = (a) => createHash('sha256').update(new Uint8Array(a.buffer, a.byteOffset, a.byteLength)).digest('hex');

// A manifest path (extension_spec/conformance/gltf_io.py decoded_accessor_paths) in a glTF-Transform document.
function accessorAt(doc, path) {
  let m = /^meshes\[(\d+)\]\.primitives\[(\d+)\]\.(attributes|targets\[(\d+)\])\.(\w+)$/.exec(path);
  if (m) {
    const prim = doc.getRoot().listMeshes()[+m[1]].listPrimitives()[+m[2]];
    return (m[3] === 'attributes' ? prim : prim.listTargets()[+m[4]]).getAttribute(m[5]);
  }
  m = /^animations\[(\d+)\]\.samplers\[(\d+)\]\.(input|output)$/.exec(path);
  assert.ok(m, `not an accessor path: ${path}`);
  const sampler = doc.getRoot().listAnimations()[+m[1]].listSamplers()[+m[2]];
  return m[3] === 'input' ? sampler.getInput() : sampler.getOutput();
}

for (const vector of manifest.vectors) {
  test(`${vector.file}: every decoded accessor has its manifest hash`, async () => {
    const file = join(conformance, vector.file);
    assert.equal(createHash('sha256').update(readFileSync(file)).digest('hex'), vector.sha256, 'not the manifest\'s file');
    const doc = await io.read(file);
    for (const [path, digest] of vector.decoded) assert.equal(sha256(floats(accessorAt(doc, path))), digest, path);
  });
}
