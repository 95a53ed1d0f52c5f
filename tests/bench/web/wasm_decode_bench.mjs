// Decode speed in Node of the morph-target animation of a glTF: our WebAssembly decoder (src/web/decoder.js, through
// tdct_gltf.js decodePrimitiveTargets as the loaders call it) on `gltf-tdct compress`'s file against meshoptimizer's
// npm MeshoptDecoder on gltfpack's file of the same input (`gltfpack -cc -af 0`), same process, same run, runs
// alternating. Mirrors tests/bench/bench_decode_vs_meshopt.cpp (results/decode_vs_meshopt.md):
//   ours    = every TDCT motion stream of the file decoded into float32 morph-target deltas, one Float32Array per
//             target and channel in the primitive's vertex order (what the three.js plugin and the glTF-Transform
//             extension hand on). The Draco base decode is not timed: the base is decoded once beforehand (a loader
//             needs the base mesh with or without morph targets, and gltfpack's base is inside its timed bufferView,
//             1 of F frames, see the output notes).
//   meshopt = MeshoptDecoder.decodeGltfBuffer (synchronous, one thread: no useWorkers) of every EXT_meshopt_compression
//             bufferView that holds a morph-target accessor, then the dequantize to float32 deltas a loader does for
//             KHR_mesh_quantization targets: one multiply per value, q * (node scale [/ 32767 or / 127 if
//             normalized]), into one Float32Array per target accessor (the C bench's "delta * step").
// Both results are checked against the input's POSITION morph targets: the error of base + delta (the position drawn
// at weight 1, so the quantisation of each file's base counts too), vertices paired by nearest base position and
// trajectory since both tools reorder vertices; rmse = mean over targets of the per-target vertex rmse, max = largest
// vertex error, both in % of the input's base bbox diagonal.
// Throughput: M vertex-frames/s = V x F / median seconds, F counting frame 0 (the base) as the C bench does.
//   node tests/bench/web/wasm_decode_bench.mjs CONVERTER [--runs N] [--warmups W] [--write FILE.md]
//        [--max-rmse PCT] [--max-error PCT] [INPUT...]
// Defaults: 21 runs after 3 warm-ups; inputs Cow and Horse gallop from ../shared/corpus/classic/. With --max-rmse
// (--max-error) the process fails unless both decoders' rmse (max err) is below PCT (% diag) on every input (the
// ctest smoke run uses them); it fails whenever a decode throws.
// Exit code 77 (ctest SKIP_RETURN_CODE) when gltfpack's node_modules are absent and CI is not set.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { loadavg, tmpdir, cpus } from 'node:os';
import { basename, dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../..');
const args = process.argv.slice(2);
const option = (name, fallback) => {
  const at = args.indexOf(name);
  return at >= 0 ? args.splice(at, 2)[1] : fallback;
};
const output = option('--write', null);
const runs = Number(option('--runs', 21));
const warmups = Number(option('--warmups', 3));
const maxRmse = option('--max-rmse', null);
const maxError = option('--max-error', null);
const [converter, ...inputArgs] = args;
if (!converter || !(runs >= 1) || !(warmups >= 0)) {
  console.error('usage: node wasm_decode_bench.mjs CONVERTER [--runs N] [--warmups W] [--write FILE.md] [--max-rmse PCT] [--max-error PCT] [INPUT...]');
  process.exit(1);
}
const competitors = join(root, 'tests/bench/competitors');
const gltfpack = join(competitors, 'node_modules/.bin/gltfpack');
const meshoptModule = join(competitors, 'node_modules/meshoptimizer/meshopt_decoder.mjs');
const webModules = join(root, 'src/web/node_modules');
for (const [what, path, install] of [['gltfpack', gltfpack, 'tests/bench/competitors/install.sh'],
                                     ['meshoptimizer', meshoptModule, 'tests/bench/competitors/install.sh'],
                                     ['the web package dependencies', webModules, 'tests/web/install.sh']]) {
  if (existsSync(path)) continue;
  const message = `${what} is not installed (${path}): run ${install}`;
  if (process.env.CI) {
    console.error(message);
    process.exit(1);
  }
  console.log(`SKIP: ${message}`);
  process.exit(77);
}

const webRequire = createRequire(join(root, 'src/web/package.json'));
const { NodeIO } = await import(pathToFileURL(webRequire.resolve('@gltf-transform/core')));
const { ALL_EXTENSIONS, KHRDracoMeshCompression } = await import(pathToFileURL(webRequire.resolve('@gltf-transform/extensions')));
const draco3d = webRequire('draco3dgltf');
const { TDCTDecoder } = await import(pathToFileURL(join(root, 'src/web/decoder.js')));
const { compressedPrimitives, decodePrimitiveTargets, primitiveLevels, readPrimitiveStream } =
  await import(pathToFileURL(join(root, 'src/web/tdct_gltf.js')));
const { EXTTdctCompression } = await import(pathToFileURL(join(root, 'src/web/gltf-transform.js')));
const { MeshoptDecoder } = await import(pathToFileURL(meshoptModule));
await Promise.all([TDCTDecoder.ready, MeshoptDecoder.ready]);

// meshopt_decoder.mjs picks its SIMD build when this module (its own detector) validates.
const simd = WebAssembly.validate(new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 4, 1, 96, 0, 0, 3, 3, 2, 0, 0, 5, 3, 1, 0, 1, 12, 1, 0, 10, 22, 2, 12, 0, 65, 0, 65, 0, 65, 0, 252, 10, 0, 0,
  11, 7, 0, 65, 0, 253, 15, 26, 11]));
const loadStart = loadavg();
const defaults = ['cow.glb', 'horse-gallop.glb'].map((f) => join(root, '../shared/corpus/classic', f));
const inputs = (inputArgs.length ? inputArgs : defaults).map((p) => resolve(p));
const work = mkdtempSync(join(tmpdir(), 'tdct-wasm-bench-'));
const io = new NodeIO().registerExtensions(ALL_EXTENSIONS)
  .registerDependencies({ 'draco3d.decoder': await draco3d.createDecoderModule() });

/** The JSON and BIN chunk of a GLB. */
function readGlb(path) {
  const glb = readFileSync(path);
  if (glb.readUInt32LE(0) !== 0x46546c67) throw new Error(`${path} is not a GLB`);
  const jsonLength = glb.readUInt32LE(12);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  const binStart = 20 + jsonLength + 8;
  const bin = new Uint8Array(glb.buffer, glb.byteOffset + binStart, glb.readUInt32LE(20 + jsonLength));
  return { json, bin };
}

const TYPED = { 5120: Int8Array, 5121: Uint8Array, 5122: Int16Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array };
const NORMALISED_MAX = { 5120: 127, 5121: 255, 5122: 32767, 5123: 65535 };
const floats = (array, normalized, max) => (array instanceof Float32Array ? array
  : Float32Array.from(array, (q) => (normalized ? Math.max(q / max, -1) : q)));

/** The input's primitives with POSITION morph targets: base positions and per-target deltas as floats. */
async function readInput(path) {
  const document = await io.read(path);
  const prims = [];
  for (const mesh of document.getRoot().listMeshes()) {
    for (const prim of mesh.listPrimitives()) {
      const targets = prim.listTargets();
      const position = prim.getAttribute('POSITION');
      if (!targets.length || !position) continue;
      const asFloats = (a) => floats(a.getArray(), a.getNormalized(), NORMALISED_MAX[a.getComponentType()]);
      prims.push({ base: asFloats(position),
                   deltas: targets.map((t) => (t.getAttribute('POSITION') ? asFloats(t.getAttribute('POSITION')) : null)) });
    }
  }
  return prims;
}

// --- ours: the timed part is decodeAll(); prepareOurs() does the untimed Draco base decode ---------------------

async function prepareOurs(path) {
  const { json, bin } = readGlb(path);
  // The Draco base, decoded once (not timed) by glTF-Transform's KHR_draco_mesh_compression (the file reader needs
  // our glTF-Transform extension too, which also decodes the targets once: unused here).
  const document = await new NodeIO().registerExtensions([KHRDracoMeshCompression, EXTTdctCompression])
    .registerDependencies({ 'draco3d.decoder': await draco3d.createDecoderModule() }).readBinary(readFileSync(path));
  const meshes = document.getRoot().listMeshes();
  const view = (i) => {
    const bv = json.bufferViews[i];
    return bin.subarray(bv.byteOffset ?? 0, (bv.byteOffset ?? 0) + bv.byteLength);
  };
  const prims = compressedPrimitives(json).map((c) => {
    const prim = meshes[c.mesh].listPrimitives()[c.primitive];
    const stream = view(c.ext.bufferView);
    const read = readPrimitiveStream(c.where, c.def, c.ext, stream);
    const bases = read.channels.map((name) => {
      const a = prim.getAttribute(name);
      return floats(a.getArray(), a.getNormalized(), NORMALISED_MAX[a.getComponentType()]);
    });
    const itemSizes = read.channels.map((name) => prim.getAttribute(name).getElementSize());
    const lodIndices = (l) => document.getRoot().listAccessors()[c.ext.lod.indices[l]].getArray();
    // The bases in stream vertex order, for the decoder call alone (decodeOnly).
    const { order } = primitiveLevels(c.where, c.def, c.ext, read.info.vertexCount, read.levelOrder,
                                      json.accessors.length, lodIndices);
    const streamBases = bases.map((values, ch) => {
      const k = itemSizes[ch], out = new Float32Array(read.info.vertexCount * 3);
      for (let v = 0; v < read.info.vertexCount; ++v) {
        for (let i = 0; i < 3; ++i) out[3 * v + i] = values[k * (order ? order[v] : v) + i];
      }
      return out;
    });
    return { c, stream, bases, itemSizes, lodIndices, streamBases, V: read.info.vertexCount, F: read.info.frameCount,
             accessorCount: json.accessors.length };
  });
  return {
    prims,
    bytes: prims.reduce((s, p) => s + p.stream.byteLength, 0),
    // What a loader does per primitive once the base is there: check the extension against the stream header, its
    // vertex order, decode into per-target float32 deltas (tdct_gltf.js, as three.js and gltf-transform.js call it).
    decodeAll() {
      return prims.map((p) => {
        const read = readPrimitiveStream(p.c.where, p.c.def, p.c.ext, p.stream);
        const levels = primitiveLevels(p.c.where, p.c.def, p.c.ext, p.V, read.levelOrder, p.accessorCount, p.lodIndices);
        return decodePrimitiveTargets(p.c.where, read, p.stream, p.bases, p.itemSizes, levels.order).targets;
      });
    },
    // The decoder.js decode() call alone (all frames as deltas, in stream order, one array per channel).
    decodeOnly() {
      return prims.map((p) => TDCTDecoder.decode(p.stream, p.streamBases,
                                                 { firstFrame: 1, frameCount: p.F - 1, outputDeltas: true }));
    },
  };
}

// --- meshopt: the timed part is decodeAll() ---------------------------------------------------------------------

function prepareMeshopt(path) {
  const { json, bin } = readGlb(path);
  // The quantisation transform gltfpack puts on the node of the mesh (uniform scale, translation).
  const nodeOf = new Map();
  for (const node of json.nodes ?? []) if (node.mesh !== undefined) nodeOf.set(node.mesh, node);
  const targetAccessors = [];  // { mesh, primitive, target, name, accessor, k }
  const views = new Set();
  (json.meshes ?? []).forEach((mesh, m) => {
    const node = nodeOf.get(m) ?? {};
    const scale = node.scale ?? [1, 1, 1];
    if (scale[0] !== scale[1] || scale[0] !== scale[2] || node.rotation)
      throw new Error(`${path}: mesh ${m}: a non-uniform quantisation transform is not handled`);
    mesh.primitives.forEach((prim, p) => (prim.targets ?? []).forEach((target, t) => {
      for (const [name, index] of Object.entries(target)) {
        const accessor = json.accessors[index];
        const bv = json.bufferViews[accessor.bufferView];
        if (!bv.extensions?.EXT_meshopt_compression) throw new Error(`${path}: accessor ${index} is not meshopt-compressed`);
        views.add(accessor.bufferView);
        // Positions are in the node's quantised space (times its scale); normals and tangents are unit vectors.
        const unit = accessor.normalized ? 1 / NORMALISED_MAX[accessor.componentType] : 1;
        targetAccessors.push({ mesh: m, primitive: p, target: t, name, accessor,
                               k: name === 'POSITION' ? unit * scale[0] : unit });
      }
    }));
  });
  const viewList = [...views].map((i) => {
    const bv = json.bufferViews[i];
    const ext = bv.extensions.EXT_meshopt_compression;
    return { index: i, ext, source: bin.subarray(ext.byteOffset ?? 0, (ext.byteOffset ?? 0) + ext.byteLength) };
  });
  let V = 0, F = 0;
  for (const [m, mesh] of (json.meshes ?? []).entries()) {
    for (const prim of mesh.primitives) {
      if (!prim.targets?.length) continue;
      V += json.accessors[prim.attributes.POSITION].count;
      F = Math.max(F, prim.targets.length + 1);
    }
  }
  return {
    json, bin, targetAccessors, V, F,
    bytes: viewList.reduce((s, v) => s + v.source.byteLength, 0),
    baseIncluded: viewList.some((v) => (json.meshes ?? []).some((mesh) => mesh.primitives.some(
      (prim) => json.accessors[prim.attributes.POSITION]?.bufferView === v.index))),
    // decodeGltfBuffer alone (the quantised values a GPU could take as they are).
    decodeOnly() {
      const decoded = new Map();
      for (const v of viewList) {
        const target = new Uint8Array(v.ext.count * v.ext.byteStride);
        MeshoptDecoder.decodeGltfBuffer(target, v.ext.count, v.ext.byteStride, v.source, v.ext.mode, v.ext.filter);
        decoded.set(v.index, target);
      }
      return decoded;
    },
    decodeAll() {
      const decoded = this.decodeOnly();
      // Dequantize: q * k per value into one float32 delta array per target accessor.
      return targetAccessors.map((t) => {
        const a = t.accessor;
        const bytes = decoded.get(a.bufferView);
        const Typed = TYPED[a.componentType];
        const stride = (json.bufferViews[a.bufferView].byteStride ?? 0) / Typed.BYTES_PER_ELEMENT;
        const q = new Typed(bytes.buffer, bytes.byteOffset + (a.byteOffset ?? 0));
        const n = a.count, k = t.k;
        const out = new Float32Array(n * 3);
        for (let i = 0; i < n; ++i) {
          const s = i * stride, d = 3 * i;
          out[d] = q[s] * k;
          out[d + 1] = q[s + 1] * k;
          out[d + 2] = q[s + 2] * k;
        }
        return out;
      });
    },
    /** Base positions of primitive (m, p) in model units, from the decoded bufferView (untimed). */
    basePositions(m, p) {
      const prim = json.meshes[m].primitives[p];
      const a = json.accessors[prim.attributes.POSITION];
      const bv = json.bufferViews[a.bufferView];
      const ext = bv.extensions?.EXT_meshopt_compression;
      let bytes;
      if (ext) {
        bytes = new Uint8Array(ext.count * ext.byteStride);
        MeshoptDecoder.decodeGltfBuffer(bytes, ext.count, ext.byteStride,
          bin.subarray(ext.byteOffset ?? 0, (ext.byteOffset ?? 0) + ext.byteLength), ext.mode, ext.filter);
      } else {
        bytes = bin.subarray(bv.byteOffset ?? 0, (bv.byteOffset ?? 0) + bv.byteLength);
      }
      const Typed = TYPED[a.componentType];
      const stride = (bv.byteStride ?? 12) / Typed.BYTES_PER_ELEMENT;
      const q = new Typed(bytes.buffer.slice(bytes.byteOffset + (a.byteOffset ?? 0)));
      const node = nodeOf.get(m) ?? {};
      const s = (node.scale ?? [1, 1, 1])[0], t = node.translation ?? [0, 0, 0];
      const unit = a.normalized ? 1 / NORMALISED_MAX[a.componentType] : 1;
      const out = new Float32Array(a.count * 3);
      for (let i = 0; i < a.count; ++i) for (let c = 0; c < 3; ++c) out[3 * i + c] = q[i * stride + c] * unit * s + t[c];
      return out;
    },
  };
}

// --- check against the input -----------------------------------------------------------------------------------

/**
 * Error of the decoded morph-target positions (base + delta: what is drawn at weight 1) against the input's. `base`:
 * the decoded file's base positions, `deltas[t]`: its decoded deltas of target t. Each decoded vertex is paired with the input vertex nearest in (base, position at
 * the middle target, position at the last target): both tools reorder vertices and seams duplicate base positions.
 */
function errorAgainstInput(input, base, deltas) {
  const T = deltas.length;
  const candidates = input.filter((p) => p.deltas.length === T && p.deltas.every((d) => d));
  if (!candidates.length) throw new Error(`no input primitive has ${T} POSITION targets`);
  const probe = [Math.floor(T / 2), T - 1];
  const key = (b, ds, v) => {
    const k = [b[3 * v], b[3 * v + 1], b[3 * v + 2]];
    for (const t of probe) for (let c = 0; c < 3; ++c) k.push(b[3 * v + c] + ds[t][3 * v + c]);
    return k;
  };
  const pool = [];
  for (const p of candidates) for (let v = 0; v < p.base.length / 3; ++v) pool.push({ p, v, k: key(p.base, p.deltas, v) });
  const V = base.length / 3;
  const match = new Array(V);
  for (let v = 0; v < V; ++v) {
    const k = key(base, deltas, v);
    let best = null, bestD = Infinity;
    for (const e of pool) {
      let d = 0;
      for (let i = 0; i < 9 && d < bestD; ++i) d += (e.k[i] - k[i]) ** 2;
      if (d < bestD) { bestD = d; best = e; }
    }
    match[v] = best;
  }
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const p of candidates) {
    for (let i = 0; i < p.base.length; ++i) { lo[i % 3] = Math.min(lo[i % 3], p.base[i]); hi[i % 3] = Math.max(hi[i % 3], p.base[i]); }
  }
  const diagonal = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  let rmseSum = 0, max = 0;
  for (let t = 0; t < T; ++t) {
    let sq = 0;
    for (let v = 0; v < V; ++v) {
      const { p, v: w } = match[v];
      let e = 0;
      for (let c = 0; c < 3; ++c) {
        e += (base[3 * v + c] + deltas[t][3 * v + c] - p.base[3 * w + c] - p.deltas[t][3 * w + c]) ** 2;
      }
      sq += e;
      max = Math.max(max, Math.sqrt(e));
    }
    rmseSum += Math.sqrt(sq / V);
  }
  return { rmse: (100 * rmseSum) / T / diagonal, max: (100 * max) / diagonal, diagonal };
}

function checkOurs(input, ours) {
  const targets = ours.decodeAll();
  return ours.prims.map((p, i) => {
    if (!p.c.ext.channels.includes('POSITION')) return null;
    const base = new Float32Array(p.V * 3);
    const k = p.itemSizes[p.c.ext.channels.indexOf('POSITION')], b = p.bases[p.c.ext.channels.indexOf('POSITION')];
    for (let v = 0; v < p.V; ++v) for (let c = 0; c < 3; ++c) base[3 * v + c] = b[k * v + c];
    return errorAgainstInput(input, base, targets[i].map((t) => t.POSITION));
  }).filter((e) => e);
}

function checkMeshopt(input, meshopt) {
  const out = meshopt.decodeAll();
  const byPrimitive = new Map();
  meshopt.targetAccessors.forEach((t, i) => {
    if (t.name !== 'POSITION') return;
    const key = `${t.mesh}/${t.primitive}`;
    if (!byPrimitive.has(key)) byPrimitive.set(key, { mesh: t.mesh, primitive: t.primitive, deltas: [] });
    byPrimitive.get(key).deltas[t.target] = out[i];
  });
  return [...byPrimitive.values()].map((p) => errorAgainstInput(input, meshopt.basePositions(p.mesh, p.primitive), p.deltas));
}

// --- run ---------------------------------------------------------------------------------------------------------

const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const worst = (errors) => ({ rmse: Math.max(...errors.map((e) => e.rmse)), max: Math.max(...errors.map((e) => e.max)) });
const rows = [];
let failed = false;
try {
  for (const input of inputs) {
    const name = basename(input).replace(/\.(glb|gltf)$/, '');
    if (!existsSync(input)) {
      if (inputArgs.length || process.env.CI) throw new Error(`${input} is missing`);
      console.log(`skip ${name}: ${input} is missing`);
      continue;
    }
    const tdctPath = join(work, `${name}.tdct.glb`), meshoptPath = join(work, `${name}.gltfpack.glb`);
    execFileSync(converter, ['compress', input, tdctPath, '--quiet']);
    execFileSync(gltfpack, ['-i', input, '-o', meshoptPath, '-cc', '-af', '0'], { stdio: 'ignore' });
    const reference = await readInput(input);
    const ours = await prepareOurs(tdctPath);
    const meshopt = prepareMeshopt(meshoptPath);
    const oursError = worst(checkOurs(reference, ours)), meshoptError = worst(checkMeshopt(reference, meshopt));
    const samples = { ours: [], meshopt: [], oursDecode: [], meshoptDecode: [] };
    const timed = { ours: () => ours.decodeAll(), meshopt: () => meshopt.decodeAll(),
                    oursDecode: () => ours.decodeOnly(), meshoptDecode: () => meshopt.decodeOnly() };
    const order = Object.keys(timed);
    for (let r = -warmups; r < runs; ++r) {
      for (const kind of r % 2 ? order : [...order].reverse()) {  // alternate who goes first
        const start = process.hrtime.bigint();
        timed[kind]();
        const ms = Number(process.hrtime.bigint() - start) / 1e6;
        if (r >= 0) samples[kind].push(ms);
      }
    }
    const V = ours.prims.reduce((s, p) => s + p.V, 0), F = Math.max(...ours.prims.map((p) => p.F));
    const vf = ours.prims.reduce((s, p) => s + p.V * p.F, 0);
    const row = { name, V, F, vf, oursBytes: ours.bytes, meshoptBytes: meshopt.bytes, meshoptV: meshopt.V,
                  meshoptF: meshopt.F, baseIncluded: meshopt.baseIncluded, oursError, meshoptError,
                  oursMs: median(samples.ours), meshoptMs: median(samples.meshopt), samples,
                  channels: ours.prims.map((p) => p.c.ext.channels.join('+')).join(', '),
                  meshoptTargets: [...new Set(meshopt.targetAccessors.map((t) => t.name))].join('+') };
    rows.push(row);
    for (const [what, limit, key] of [['rmse', maxRmse, 'rmse'], ['max err', maxError, 'max']]) {
      if (limit !== null && !(oursError[key] < Number(limit) && meshoptError[key] < Number(limit))) {
        console.error(`FAIL ${name}: ${what} ours ${oursError[key]} / meshopt ${meshoptError[key]} % diag is not below ${limit}`);
        failed = true;
      }
    }
  }
} finally {
  rmSync(work, { recursive: true, force: true });
}
const loadEnd = loadavg();

const f = (x, d = 2) => x.toFixed(d);
const rate = (vf, ms) => vf / (ms * 1e3);  // M vertex-frames per second
const table = [
  '| asset | V x F | our stream bytes | gltfpack morph bufferView bytes | ours ms (median) | ours M vf/s | meshopt + dequantize ms (median) | meshopt M vf/s | ours / meshopt speed | rmse % diag (ours; meshopt) | max err % diag (ours; meshopt) |',
  '|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|',
  ...rows.map((r) => {
    const ratio = r.meshoptMs / r.oursMs;
    const meshoptVf = r.meshoptV * r.meshoptF;
    const oursDecode = median(r.samples.oursDecode), meshoptDecode = median(r.samples.meshoptDecode);
    return `| ${r.name} | ${r.V} x ${r.F} | ${r.oursBytes} | ${r.meshoptBytes} | ${f(r.oursMs, 3)} | ` +
           `${f(rate(r.vf, r.oursMs))} (decode() only: ${f(rate(r.vf, oursDecode))}) | ${f(r.meshoptMs, 3)} | ` +
           `${f(rate(meshoptVf, r.meshoptMs))} (decode only: ${f(rate(meshoptVf, meshoptDecode))}) | **${f(ratio, 3)}** | ` +
           `${f(r.oursError.rmse, 4)}; ${f(r.meshoptError.rmse, 4)} | ${f(r.oursError.max, 4)}; ${f(r.meshoptError.max, 4)} |`;
  }),
];
const stats = (s) => `min ${f(Math.min(...s), 3)} / median ${f(median(s), 3)} / max ${f(Math.max(...s), 3)} ms`;
const command = `node tests/bench/web/wasm_decode_bench.mjs ${process.argv.slice(2).join(' ')}`;
const notes = [
  `- Command: \`${command}\` (converter: default preset).`,
  `- Node ${process.version}, ${cpus().length} hardware threads, ${cpus()[0]?.model ?? 'unknown CPU'}; load average at start ` +
    `${loadStart.map((x) => f(x)).join(' ')}, at end ${loadEnd.map((x) => f(x)).join(' ')}.`,
  `- ${runs} runs after ${warmups} warm-ups per asset, the two decoders alternating (who goes first alternates too), ` +
    'timed with process.hrtime.bigint(); both single-threaded (MeshoptDecoder.decodeGltfBuffer is synchronous; no ' +
    `useWorkers). MeshoptDecoder: meshoptimizer npm 1.2.0, its ${simd ? 'SIMD' : 'scalar'} build (chosen by the decoder itself).`,
  '- Ours: decodePrimitiveTargets (src/web/tdct_gltf.js) of every EXT_tdct_compression primitive, i.e. the header ' +
    'check, the wasm decode of all frames as deltas, and the copy into one Float32Array per target and channel, as ' +
    'the three.js plugin and the glTF-Transform extension do; the Draco base decode is not timed (a loader needs the ' +
    'base mesh either way). meshopt: decodeGltfBuffer of each EXT_meshopt_compression bufferView holding a morph-target ' +
    'accessor, then q * k into one Float32Array per target accessor (k = node scale for int16 positions, 1/127 for ' +
    'normalized int8 normals: the C bench\'s "delta * step").',
  '- "decode() only": TDCTDecoder.decode of the streams (bases already in stream order, the result left in ' +
    'stream order, one array per channel) without the per-target arrays; meshopt "decode only": decodeGltfBuffer ' +
    'without the dequantize. All four timed alternately in the same runs.',
  '- M vf/s = V x F / median time, F counting frame 0 (the base) as tests/bench/results/decode_vs_meshopt.md does. ' +
    'Bytes: our motion streams; gltfpack\'s compressed bytes of those bufferViews.',
  '- Check: decoded POSITION targets against the input\'s, as positions base + delta (the vertex drawn at weight 1, so ' +
    'each file\'s base quantisation counts too), each decoded vertex paired with the nearest ' +
    'input vertex in (base, middle-target and last-target positions); rmse = mean over targets of the per-target ' +
    'vertex rmse, max = largest vertex error, % of the input base bbox diagonal.',
  ...rows.map((r) => `- ${r.name}: ours decodes ${r.channels}, gltfpack stores ${r.meshoptTargets} targets` +
    ` (${r.meshoptV} x ${r.meshoptF})${r.baseIncluded ? ', and its morph bufferView also holds the base POSITION (1 of F frames, decoded in the timed part)' : ''}; ` +
    `ours ${stats(r.samples.ours)}, ours decode() only ${stats(r.samples.oursDecode)}, meshopt + dequantize ` +
    `${stats(r.samples.meshopt)}, meshopt decode only ${stats(r.samples.meshoptDecode)}.`),
];
const text = `${table.join('\n')}\n\n${notes.join('\n')}\n`;
console.log(text);
if (output) {
  writeFileSync(output, `# WebAssembly decode in Node: ours vs meshoptimizer's npm decoder (tests/bench/web/wasm_decode_bench.mjs)\n\n${text}`);
}
if (!rows.length) {
  console.log('SKIP: none of the inputs is present');
  process.exit(process.env.CI ? 1 : 77);
}
if (failed) process.exit(1);
