// gltf-tdct/gltf-transform under node:test: NodeIO with EXTTdctCompression (and KHRDracoMeshCompression) reads
// compressed files into documents whose morph-target and sampler accessors equal bit for bit those of the
// `gltf-tdct decompress`ed file, writes them back as plain glTF, and rejects a damaged stream with an error that
// names the primitive. The files are made with the converter (env TDCT_CONVERTER, default build/converter/gltf-tdct).
//   TDCT_CONVERTER=build/converter/gltf-tdct node --test tests/web/node/gltf-transform.test.mjs
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('../../../', import.meta.url));
const require = createRequire(join(root, 'src/web/package.json'));
const { NodeIO } = await import(require.resolve('@gltf-transform/core'));
const { KHRDracoMeshCompression } = await import(require.resolve('@gltf-transform/extensions'));
const draco3d = require('draco3dgltf');
const { EXTTdctCompression, TDCTLoadError } = await import('../../../src/web/gltf-transform.js');

const converter = process.env.TDCT_CONVERTER ?? join(root, 'build/converter/gltf-tdct');
assert.ok(existsSync(converter), `${converter} is missing: build the converter (or set TDCT_CONVERTER)`);
const work = mkdtempSync(join(tmpdir(), 'tdct-gltf-transform-'));
after(() => rmSync(work, { recursive: true, force: true }));

await EXTTdctCompression.ready;
const decoder = await draco3d.createDecoderModule();
const silent = { debug() {}, info() {}, warn() {}, error: console.error };
const io = new NodeIO().setLogger(silent).registerExtensions([KHRDracoMeshCompression, EXTTdctCompression])
  .registerDependencies({ 'draco3d.decoder': decoder });
const plainIo = new NodeIO().setLogger(silent);

function make(input, name, options) {
  const out = join(work, `${name}.glb`), plain = join(work, `${name}.plain.glb`);
  execFileSync(converter, ['compress', input, out, '--quiet', ...options]);
  execFileSync(converter, ['decompress', out, plain]);
  return { out, plain };
}

const bits = (a) => new Uint8Array(a.buffer, a.byteOffset, a.byteLength);
// Every morph-target and sampler accessor of two documents, in document order.
function compared(doc) {
  const arrays = [];
  doc.getRoot().listMeshes().forEach((mesh, m) => mesh.listPrimitives().forEach((prim, p) => {
    const where = `meshes[${m}].primitives[${p}]`;
    arrays.push([`${where} POSITION`, prim.getAttribute('POSITION').getArray()]);
    prim.listTargets().forEach((target, t) => {
      for (const s of target.listSemantics()) arrays.push([`${where} target ${t} ${s}`, target.getAttribute(s).getArray()]);
    });
  }));
  doc.getRoot().listAnimations().forEach((anim, a) => anim.listSamplers().forEach((s, i) => {
    arrays.push([`animations[${a}] sampler ${i} input`, s.getInput().getArray()]);
    arrays.push([`animations[${a}] sampler ${i} output`, s.getOutput().getArray()]);
  }));
  return arrays;
}

const corpus = join(root, '../shared/corpus');
const cases = [
  ['gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf', 'sphere-default', []],
  ['gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf', 'sphere-lod', ['--lod', '3']],
  ['gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf', 'cube-nodraco', ['--no-draco']],
];
if (existsSync(corpus)) cases.push([join(corpus, 'RobotExpressive/RobotExpressive.glb'), 'robot', []]);
else if (process.env.CI) assert.fail(`${corpus} is missing and CI is set`);

for (const [input, name, options] of cases) {
  test(`${name}: read equals gltf-tdct decompress bit for bit, written back plain`, async () => {
    const { out, plain } = make(input.startsWith('/') ? input : join(root, input), name, options);
    const doc = await io.read(out);
    const want = compared(await plainIo.read(plain));
    const got = compared(doc);
    assert.equal(got.length, want.length);
    let floats = 0, nonzero = 0;
    got.forEach(([what, array], i) => {
      assert.equal(what, want[i][0]);
      assert.ok(array, `${what}: no data`);
      assert.deepEqual(bits(array), bits(want[i][1]), what);
      floats += array.length;
      if (/target/.test(what)) for (const v of array) if (v !== 0) ++nonzero;
    });
    assert.ok(floats > 0 && nonzero > 0, `${name}: compared ${floats} floats, ${nonzero} nonzero target values`);
    assert.equal(doc.getRoot().listExtensionsUsed().some((e) => e.extensionName === 'EXT_tdct_compression'), false);
    // Written back without our extension, it is an ordinary file for a reader that has never heard of it.
    const glb = await new NodeIO().setLogger(silent).writeBinary(doc);
    const json = JSON.parse(Buffer.from(glb.subarray(20, 20 + new DataView(glb.buffer, glb.byteOffset).getUint32(12, true))));
    assert.ok(!JSON.stringify(json).includes('EXT_tdct_compression'));
    const again = compared(await plainIo.readBinary(glb));
    again.forEach(([what, array], i) => assert.deepEqual(bits(array), bits(want[i][1]), `rewritten ${what}`));
  });
}

test('a damaged motion stream fails the read with an error naming the primitive', async () => {
  const { out } = make(join(root, 'gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf'), 'damaged', []);
  const bytes = readFileSync(out);
  const jsonLength = bytes.readUInt32LE(12);
  const json = JSON.parse(bytes.subarray(20, 20 + jsonLength));
  const bv = json.bufferViews[json.meshes[0].primitives[0].extensions.EXT_tdct_compression.bufferView];
  bytes[20 + jsonLength + 8 + (bv.byteOffset ?? 0) + Math.floor(bv.byteLength / 2)] ^= 0x21;
  writeFileSync(out, bytes);
  await assert.rejects(io.read(out), (e) => e instanceof TDCTLoadError && /meshes\[0\]\.primitives\[0\]: stream/.test(e.message));
});
