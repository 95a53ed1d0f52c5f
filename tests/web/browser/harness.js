// Functions the browser test (run.mjs) calls with page.evaluate: load a compressed file with three.js + the plugin
// and its decompressed twin with the plain GLTFLoader, and compare the morph attributes and animation tracks bit for
// bit; render a frame; load damaged files; load progressively.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { TDCTLoaderPlugin, getTDCTState, loadTDCTProgressive } from 'gltf-tdct/three';

const draco = new DRACOLoader().setDecoderPath(`${window.THREE_BASE}examples/jsm/libs/draco/`);
const tdctLoader = () => new GLTFLoader().setDRACOLoader(draco).register((parser) => new TDCTLoaderPlugin(parser));
const plainLoader = () => new GLTFLoader();

// Everything compared, as arrays of the same length and order for both files.
function snapshot(gltf) {
  const meshes = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    const g = o.geometry;
    const morph = {};
    for (const [name, list] of Object.entries(g.morphAttributes)) morph[name] = list.map((a) => a.array);
    // Texture coordinate sets too: the Draco extension may map two of them to one Draco attribute (equal copies).
    const uvs = {};
    for (const [name, a] of Object.entries(g.attributes)) if (name.startsWith('uv')) uvs[name] = a.array;
    meshes.push({ name: o.name, position: g.attributes.position.array, index: g.index?.array ?? null, morph, uvs });
  });
  const tracks = [];
  // Unnamed nodes are named by their uuid, which differs from load to load.
  const uuid = /[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}/gi;
  for (const clip of gltf.animations)
    for (const t of clip.tracks)
      tracks.push({ name: `${clip.name}/${t.name.replace(uuid, 'uuid')}`, times: t.times, values: t.values });
  return { meshes, tracks, durations: gltf.animations.map((c) => c.duration) };
}

const bits = (a) => (a instanceof Float32Array ? new Uint32Array(a.buffer, a.byteOffset, a.length) : a);
function sameBits(a, b) {
  if (!a || !b || a.length !== b.length) return false;
  const x = bits(a), y = bits(b);
  for (let i = 0; i < x.length; ++i) if (x[i] !== y[i]) return false;
  return true;
}

// The differences between two snapshots (empty: equal), and what was compared.
function diff(got, want) {
  const problems = [];
  let morphFloats = 0, trackFloats = 0, nonzeroMorph = 0, uvFloats = 0;
  if (got.meshes.length !== want.meshes.length) problems.push(`${got.meshes.length} meshes, expected ${want.meshes.length}`);
  got.meshes.forEach((m, i) => {
    const w = want.meshes[i];
    if (!w) return;
    if (!sameBits(m.position, w.position)) problems.push(`mesh ${i} (${m.name}): base positions differ`);
    if (!sameBits(m.index ?? [], w.index ?? [])) problems.push(`mesh ${i} (${m.name}): indices differ`);
    for (const name of new Set([...Object.keys(m.uvs), ...Object.keys(w.uvs)])) {
      uvFloats += m.uvs[name]?.length ?? 0;
      if (!sameBits(m.uvs[name], w.uvs[name])) problems.push(`mesh ${i} (${m.name}): ${name} differs`);
    }
    const names = new Set([...Object.keys(m.morph), ...Object.keys(w.morph)]);
    for (const name of names) {
      const a = m.morph[name] ?? [], b = w.morph[name] ?? [];
      if (a.length !== b.length) problems.push(`mesh ${i} ${name}: ${a.length} targets, expected ${b.length}`);
      a.forEach((arr, t) => {
        morphFloats += arr.length;
        for (const v of arr) if (v !== 0) ++nonzeroMorph;
        if (!sameBits(arr, b[t])) problems.push(`mesh ${i} (${m.name}) ${name} target ${t} differs`);
      });
    }
  });
  if (got.tracks.length !== want.tracks.length) problems.push(`${got.tracks.length} tracks, expected ${want.tracks.length}`);
  got.tracks.forEach((t, i) => {
    const w = want.tracks[i];
    if (!w) return;
    trackFloats += t.times.length + t.values.length;
    if (t.name !== w.name) problems.push(`track ${i}: ${t.name}, expected ${w.name}`);
    if (!sameBits(t.times, w.times)) problems.push(`track ${t.name}: times differ`);
    if (!sameBits(t.values, w.values)) problems.push(`track ${t.name}: values differ`);
  });
  if (!sameBits(new Float32Array(got.durations), new Float32Array(want.durations))) problems.push('clip durations differ');
  return { problems: problems.slice(0, 20), problemCount: problems.length, meshes: got.meshes.length,
           morphFloats, nonzeroMorph, tracks: got.tracks.length, trackFloats, uvFloats };
}

// Renders one frame of the scene (animations advanced by half a second) and reports WebGL errors.
function renderFrame(gltf) {
  const canvas = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
  const shaderErrors = [];
  renderer.debug.onShaderError = (gl, program) => shaderErrors.push(String(gl.getProgramInfoLog(program)));
  const scene = new THREE.Scene();
  const background = [51, 102, 153];
  scene.background = new THREE.Color().setRGB(...background.map((c) => c / 255), THREE.SRGBColorSpace);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 3));
  scene.add(gltf.scene);
  // Both faces, so that a lone triangle seen from behind still covers pixels.
  gltf.scene.traverse((o) => { if (o.isMesh) for (const m of [o.material].flat()) m.side = THREE.DoubleSide; });
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const center = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3()).length() || 1;
  const camera = new THREE.PerspectiveCamera(45, 1, size / 100, size * 100);
  camera.position.copy(center).add(new THREE.Vector3(0.3, 0.3, 1).multiplyScalar(size));
  camera.lookAt(center);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  for (const clip of gltf.animations) mixer.clipAction(clip).play();
  mixer.update(0.5);
  renderer.render(scene, camera);
  const gl = renderer.getContext();
  const glError = gl.getError();
  const pixels = new Uint8Array(256 * 256 * 4);
  gl.readPixels(0, 0, 256, 256, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  let lit = 0;
  for (let i = 0; i < pixels.length; i += 4)
    if (Math.abs(pixels[i] - background[0]) + Math.abs(pixels[i + 1] - background[1]) + Math.abs(pixels[i + 2] - background[2]) > 6) ++lit;
  const webgl2 = renderer.capabilities.isWebGL2 ?? true;
  renderer.dispose();
  return { glError, shaderErrors, litPixels: lit, webgl2 };
}

window.harness = {
  // gltf-tdct/decoder in a module worker: decodes the golden stream there; the result is compared with the native
  // decoder's output (tests/codec/golden).
  async decodeInWorker() {
    const decoderUrl = new URL('../../../src/web/decoder.js', import.meta.url).href;
    const golden = new URL('../../codec/golden/', import.meta.url).href;
    const source = `import { TDCTDecoder } from '${decoderUrl}';
      self.onmessage = async ({ data }) => {
        try {
          await TDCTDecoder.ready;
          postMessage({ out: TDCTDecoder.decode(new Uint8Array(data.stream), new Float32Array(data.base)) });
        } catch (e) { postMessage({ error: String(e) }); }
      };`;
    const worker = new Worker(URL.createObjectURL(new Blob([source], { type: 'text/javascript' })), { type: 'module' });
    const [stream, expected] = await Promise.all(['golden_v1_0_grid.tdct', 'golden_v1_0_grid.f32']
      .map(async (f) => (await fetch(golden + f)).arrayBuffer()));
    const base = new Float32Array(36 * 3);
    for (let y = 0; y < 6; ++y)
      for (let x = 0; x < 6; ++x) base.set([Math.fround(x / 5), Math.fround(y / 5), 0], 3 * (y * 6 + x));
    const reply = await new Promise((resolve) => {
      worker.onmessage = (e) => resolve(e.data);
      worker.onerror = (e) => resolve({ error: String(e.message ?? e) });
      worker.postMessage({ stream, base: base.buffer });
    });
    worker.terminate();
    if (reply.error) return { error: reply.error };
    return { floats: reply.out.length, equal: sameBits(reply.out, new Float32Array(expected)) };
  },
  async compare(url, plainUrl, render) {
    const [gltf, plain] = await Promise.all([tdctLoader().loadAsync(url), plainLoader().loadAsync(plainUrl)]);
    const result = diff(snapshot(gltf), snapshot(plain));
    const state = getTDCTState(gltf);
    result.primitivesDecoded = state?.primitives.length ?? 0;
    result.levels = state?.primitives.map((p) => p.vertexCounts.length) ?? [];
    if (render) result.render = renderFrame(gltf);
    return result;
  },
  // Resolves with the load's error message; a successful load is a failure of the test.
  async loadExpectingError(url) {
    return new Promise((resolve) => {
      tdctLoader().load(url, () => resolve({ loaded: true }), undefined, (e) => resolve({ loaded: false, message: String(e?.message ?? e) }));
    });
  },
  async progressive(url, plainUrl) {
    const updates = [];
    let first = null;
    const { gltf, done } = await loadTDCTProgressive(tdctLoader(), url, {
      onUpdate: (g, u) => {
        updates.push(u);
        // The first (coarsest) state, copied before the refinements overwrite it.
        if (!first) first = JSON.parse(JSON.stringify(snapshot(g).meshes.map((m) => Object.values(m.morph).flat().map((a) => Array.from(a)))));
      },
    });
    await done;
    const plain = await plainLoader().loadAsync(plainUrl);
    const want = snapshot(plain);
    const result = diff(snapshot(gltf), want);
    const full = want.meshes.map((m) => Object.values(m.morph).flat().map((a) => Array.from(a)));
    result.firstDiffersFromFull = JSON.stringify(first) !== JSON.stringify(full);
    result.updates = updates;
    return result;
  },
};
window.harnessReady = true;
