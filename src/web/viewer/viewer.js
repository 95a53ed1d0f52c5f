// The gltf-tdct viewer (index.html): loads a file with three.js + TDCTLoaderPlugin (a GLB from ?url= progressively,
// over HTTP Range requests), plays its animations, and shows its bytes by part, the decode times, the stream layers
// as they arrive and a level-of-detail switch. window.viewerStats holds what the panels show (the browser test
// reads it); document.body.dataset.state is 'loading', 'loaded' (all layers in) or 'error'.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TDCTLoaderPlugin, getTDCTState, loadTDCTProgressive } from '../three.js';

const $ = (id) => document.getElementById(id);
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(devicePixelRatio, 2));
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x2a3140);
scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, 2, 1.5);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, renderer.domElement);
const clock = new THREE.Clock();
const draco = new DRACOLoader().setDecoderPath(`${window.THREE_BASE}examples/jsm/libs/draco/`);

let current = null;   // { gltf, mixer, action, root }
let playing = true;

function resize() {
  const { clientWidth: w, clientHeight: h } = view;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
new ResizeObserver(resize).observe(view);
resize();
renderer.setAnimationLoop(() => {
  const dt = clock.getDelta();
  if (current?.mixer && playing) {
    current.mixer.update(dt);
    const clip = current.action.getClip();
    $('timeline').value = String(clip.duration ? (current.action.time % clip.duration) / clip.duration : 0);
    $('time').textContent = `${current.action.time.toFixed(2)} s`;
  }
  controls.update();
  renderer.render(scene, camera);
});

const kb = (n) => (n >= 1e6 ? `${(n / 1e6).toFixed(2)} MB` : n >= 1e3 ? `${(n / 1e3).toFixed(1)} kB` : `${n} B`);
const row = (cells) => `<tr>${cells.map((c, i) => `<td${i ? ' class="n"' : ''}>${c}</td>`).join('')}</tr>`;

// The file's bytes by part, from its JSON: every bufferView is Draco base, motion stream, keyed tracks, texture
// or other binary data; a GLB's JSON chunk (with the GLB and chunk headers) makes up the rest of the file.
export function bytesByPart(json, fileSize, isGlb) {
  const role = new Map();
  for (const mesh of json.meshes ?? [])
    for (const p of mesh.primitives ?? []) {
      const d = p.extensions?.KHR_draco_mesh_compression?.bufferView, t = p.extensions?.EXT_tdct_compression?.bufferView;
      if (d !== undefined) role.set(d, 'dracoBase');
      if (t !== undefined) role.set(t, 'motion');
    }
  for (const a of json.animations ?? []) {
    const t = a.extensions?.EXT_tdct_compression?.bufferView;
    if (t !== undefined) role.set(t, 'tracks');
  }
  for (const image of json.images ?? []) if (image.bufferView !== undefined) role.set(image.bufferView, 'textures');
  const parts = { json: 0, dracoBase: 0, motion: 0, tracks: 0, textures: 0, other: 0 };
  (json.bufferViews ?? []).forEach((bv, i) => { parts[role.get(i) ?? 'other'] += bv.byteLength; });
  if (isGlb && fileSize) {
    const bin = json.buffers?.[0] && json.buffers[0].uri === undefined ? json.buffers[0].byteLength : -1;
    const binChunk = bin >= 0 ? 8 + Math.ceil(bin / 4) * 4 : 0;
    parts.json = fileSize - binChunk;  // GLB header, JSON chunk
    // Padding between bufferViews belongs to the BIN chunk but to no bufferView.
    parts.other += Math.max(0, binChunk - (parts.dracoBase + parts.motion + parts.tracks + parts.textures + parts.other));
  } else if (fileSize) parts.json = fileSize;
  return parts;
}

function showBytes(parts) {
  const names = { json: 'JSON', dracoBase: 'Draco base', motion: 'Motion (TDCT)', tracks: 'Tracks (TDCT)',
                  textures: 'Textures', other: 'Other binary' };
  const total = Object.values(parts).reduce((a, b) => a + b, 0);
  $('bytes').innerHTML = Object.entries(names).map(([k, n]) => row([n, kb(parts[k]), `${total ? (100 * parts[k] / total).toFixed(1) : 0} %`])).join('') +
    row(['<b>Total</b>', `<b>${kb(total)}</b>`, '']);
}

function showDecode(stats) {
  const rows = stats.primitives.map((p) => row([`${p.where.replace('.primitives', '')} ${p.vertices}v×${p.frames}`,
    `${p.layersDecoded}/${p.layerCount} layers`, `${p.decodeMs.toFixed(1)} ms`]));
  if (stats.tracks.length) {
    const bytes = stats.tracks.reduce((a, t) => a + t.bytes, 0), ms = stats.tracks.reduce((a, t) => a + t.decodeMs, 0);
    rows.push(row([`tracks of ${stats.tracks.length} animations`, kb(bytes), `${ms.toFixed(1)} ms`]));
  }
  rows.push(row(['<b>Load (fetch + parse + decode)</b>', '', `<b>${stats.loadMs.toFixed(0)} ms</b>`]));
  $('decode').innerHTML = rows.join('');
}

function collectStats(gltf) {
  const state = getTDCTState(gltf);
  const s = window.viewerStats;
  s.primitives = (state?.primitives ?? []).map((p) => ({
    where: p.where, vertices: p.read.info.vertexCount, frames: p.read.info.frameCount, layersDecoded: p.layersDecoded,
    layerCount: p.layerCount, decodeMs: p.decodeMs, streamBytes: p.bytes, levels: p.vertexCounts,
  }));
  s.tracks = (state?.tracks ?? []).map((t) => ({ ...t }));
  s.decodeMs = s.primitives.reduce((a, p) => a + p.decodeMs, 0) + s.tracks.reduce((a, t) => a + t.decodeMs, 0);
  showDecode(s);
}

function setupLod(gltf) {
  const state = getTDCTState(gltf);
  const levelled = (state?.primitives ?? []).filter((p) => p.levelIndices.length > 1);
  const count = Math.max(0, ...levelled.map((p) => p.levelIndices.length));
  const select = $('lod');
  select.innerHTML = '';
  for (let k = 0; k < Math.max(count, 1); ++k) {
    const vertices = levelled.reduce((a, p) => a + p.vertexCounts[Math.max(0, p.vertexCounts.length - 1 - k)], 0);
    select.add(new Option(k === 0 ? `full${count ? ` (${vertices} vertices)` : ''}` : `${k} coarser (${vertices} vertices)`, String(k)));
  }
  select.disabled = count < 2;
  select.onchange = () => {
    const k = Number(select.value);
    for (const p of levelled) p.geometry.setIndex(p.levelIndices[Math.max(0, p.levelIndices.length - 1 - k)]);
    window.viewerStats.lod = k;
  };
  window.viewerStats.lodLevels = count;
}

function setupAnimation(gltf, root) {
  const mixer = new THREE.AnimationMixer(root);
  const clipSelect = $('clip');
  clipSelect.innerHTML = '';
  gltf.animations.forEach((c, i) => clipSelect.add(new Option(c.name || `animation ${i}`, String(i))));
  const has = gltf.animations.length > 0;
  for (const id of ['clip', 'timeline', 'play']) $(id).disabled = !has;
  if (!has) return { mixer: null, action: null };
  const entry = { mixer, action: null };
  const select = (i) => {
    mixer.stopAllAction();
    entry.action = mixer.clipAction(gltf.animations[i]).play();
  };
  select(0);
  clipSelect.onchange = () => select(Number(clipSelect.value));
  $('timeline').oninput = () => {
    const clip = entry.action.getClip();
    entry.action.time = Number($('timeline').value) * clip.duration;
    mixer.update(0);
    $('time').textContent = `${entry.action.time.toFixed(2)} s`;
  };
  $('play').onclick = () => {
    playing = !playing;
    $('play').textContent = playing ? 'Pause' : 'Play';
  };
  return entry;
}

function show(gltf) {
  if (current) scene.remove(current.root);
  const root = gltf.scene;
  scene.add(root);
  const box = new THREE.Box3().setFromObject(root);
  const center = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3()).length() || 1;
  camera.near = size / 100;
  camera.far = size * 100;
  camera.position.copy(center).add(new THREE.Vector3(0.35, 0.3, 1).normalize().multiplyScalar(size * 1.1));
  camera.updateProjectionMatrix();
  controls.target.copy(center);
  current = { gltf, root, ...setupAnimation(gltf, root) };
  setupLod(gltf);
  $('drop').classList.add('hidden');
}

function loader(manager) {
  return new GLTFLoader(manager).setDRACOLoader(draco).register((parser) => new TDCTLoaderPlugin(parser));
}

function begin(name) {
  document.body.dataset.state = 'loading';
  $('name').textContent = name;
  $('error').textContent = '';
  $('layers').innerHTML = '';
  window.viewerStats = { name, layersArrived: [], primitives: [], tracks: [], loadMs: 0 };
  return performance.now();
}

function failed(e) {
  console.error(e);
  $('error').textContent = String(e?.message ?? e);
  document.body.dataset.state = 'error';
}

async function openUrl(url) {
  const start = begin(url.split('/').pop());
  try {
    const s = window.viewerStats;
    if (/\.glb($|\?)/i.test(url)) {
      const { gltf, done } = await loadTDCTProgressive(new GLTFLoader().setDRACOLoader(draco), url, {
        onUpdate: (g, u) => {
          s.layersArrived.push({ ...u, ms: performance.now() - start });
          $('layers').insertAdjacentHTML('beforeend', `<li>layer ${u.layer + 1}/${u.layers}: ${kb(u.bytes)} of ${kb(u.total)}, ${(performance.now() - start).toFixed(0)} ms</li>`);
          s.fileBytes = u.total;
          if (s.parts) collectStats(g);
        },
      });
      s.loadMs = performance.now() - start;  // to the first displayable state
      s.parts = bytesByPart(gltf.parser.json, s.fileBytes, true);
      showBytes(s.parts);
      show(gltf);
      collectStats(gltf);
      await done;
      collectStats(gltf);
    } else {
      const gltf = await loader().loadAsync(url);
      s.loadMs = performance.now() - start;
      s.parts = bytesByPart(gltf.parser.json, 0, false);
      showBytes(s.parts);
      show(gltf);
      collectStats(gltf);
    }
    document.body.dataset.state = 'loaded';
  } catch (e) {
    failed(e);
  }
}

async function openFiles(files) {
  const main = files.find((f) => /\.(glb|gltf)$/i.test(f.name));
  if (!main) return failed(new Error('no .glb or .gltf among the files'));
  const start = begin(main.name);
  try {
    const urls = new Map(files.map((f) => [f.name, URL.createObjectURL(f)]));
    const manager = new THREE.LoadingManager();
    manager.setURLModifier((u) => urls.get(decodeURIComponent(u.split('/').pop())) ?? u);
    const gltf = await loader(manager).loadAsync(urls.get(main.name));
    const s = window.viewerStats;
    s.loadMs = performance.now() - start;
    s.fileBytes = main.size;
    s.layersArrived.push({ layer: 0, layers: 1, bytes: main.size, total: main.size, ms: s.loadMs });
    $('layers').innerHTML = `<li>whole file (${kb(main.size)}), ${s.loadMs.toFixed(0)} ms</li>`;
    s.parts = bytesByPart(gltf.parser.json, main.size, /\.glb$/i.test(main.name));
    showBytes(s.parts);
    show(gltf);
    collectStats(gltf);
    document.body.dataset.state = 'loaded';
  } catch (e) {
    failed(e);
  }
}

view.addEventListener('dragover', (e) => { e.preventDefault(); view.classList.add('dragging'); });
view.addEventListener('dragleave', () => view.classList.remove('dragging'));
view.addEventListener('drop', (e) => {
  e.preventDefault();
  view.classList.remove('dragging');
  openFiles([...e.dataTransfer.files]);
});
$('file').addEventListener('change', (e) => openFiles([...e.target.files]));
const url = new URLSearchParams(location.search).get('url');
if (url) openUrl(new URL(url, location.href).href);
else document.body.dataset.state = 'idle';
