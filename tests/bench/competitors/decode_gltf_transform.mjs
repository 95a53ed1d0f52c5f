// Decodes a gltfpack / gltf-transform output (EXT_meshopt_compression, KHR_draco_mesh_compression) with the
// glTF-Transform reader and the npm meshoptimizer / draco3dgltf decoders, and writes it back as a .glb without
// those two extensions (quantized attributes, KHR_mesh_quantization, are kept: a loader uploads them as they are).
// This is the competitor side of the decode timing in run_competitors.sh: the shell times this whole script
// (node start-up, module loading, WASM decoder set-up, read + decode, write), and the script prints on stdout a
// JSON line with the in-process time of `io.read()` alone (decoders ready; median of REPEAT reads, default 3).
// usage: node decode_gltf_transform.mjs IN OUT [REPEAT]     or     node decode_gltf_transform.mjs --load-only
//   --load-only: loads the modules and sets up the decoders, then exits (the fixed start-up cost).
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { MeshoptDecoder } from 'meshoptimizer';
import draco3d from 'draco3dgltf';

const [input, output, repeatArg] = process.argv.slice(2);
await MeshoptDecoder.ready;
const io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({
  'meshopt.decoder': MeshoptDecoder,
  'draco3d.decoder': await draco3d.createDecoderModule(),
});
if (input === '--load-only') process.exit(0);

const repeat = Math.max(1, Number(repeatArg ?? 3));
const times = [];
let doc;
for (let i = 0; i < repeat; ++i) {
  const t0 = process.hrtime.bigint();
  doc = await io.read(input);
  times.push(Number(process.hrtime.bigint() - t0) / 1e6);
}
const removed = [];
for (const ext of doc.getRoot().listExtensionsUsed()) {
  if (ext.extensionName === 'EXT_meshopt_compression' || ext.extensionName === 'KHR_draco_mesh_compression') {
    removed.push(ext.extensionName);
    ext.dispose();
  }
}
await io.write(output, doc);
times.sort((a, b) => a - b);
console.log(JSON.stringify({ readMs: times[Math.floor(times.length / 2)], readRuns: times, removed }));
