// gltf-tdct/three: EXT_tdct_compression for three.js's GLTFLoader.
//
//   import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
//   import { TDCTLoaderPlugin } from 'gltf-tdct/three';
//   const loader = new GLTFLoader().register((parser) => new TDCTLoaderPlugin(parser));
//   // (files compressed with Draco bases, the default of `gltf-tdct compress`, also need loader.setDRACOLoader)
//
// The plugin fills the morph targets of every compressed primitive and the sampler accessors of every compressed
// animation with exactly the float32 values `gltf-tdct decompress` writes. loadTDCTProgressive() loads a GLB with
// HTTP Range requests: the animation shows from the first layers of the streams and refines as the rest arrives.
import { BufferAttribute } from 'three';
import {
  EXTENSION_NAME, TDCTLoadError, checkPrimitiveAccessors, compressedPrimitives, decodeAnimationTracks,
  decodePrimitiveTargets, primitiveLevels, readPrimitiveStream, accessorUseCounts,
} from './tdct_gltf.js';
import { TDCTDecoder } from './decoder.js';

export { TDCTLoadError };
const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };
const ATTRIBUTE = { POSITION: 'position', NORMAL: 'normal', TANGENT: 'tangent' };
const states = new WeakMap();  // parser -> the plugin's record of what it decoded (getTDCTState)
const now = () => globalThis.performance?.now() ?? Date.now();

/** What the plugin decoded for a loaded glTF (or undefined when it carried no EXT_tdct_compression). */
export function getTDCTState(gltf) {
  return states.get(gltf.parser);
}

// An attribute's values as a packed Float32Array (itemSize components per vertex).
function attributeFloats(attribute) {
  if (!attribute.isInterleavedBufferAttribute && attribute.array instanceof Float32Array && !attribute.normalized)
    return attribute.array.subarray(0, attribute.count * attribute.itemSize);
  const out = new Float32Array(attribute.count * attribute.itemSize);
  for (let i = 0; i < attribute.count; ++i)
    for (let c = 0; c < attribute.itemSize; ++c) out[i * attribute.itemSize + c] = attribute.getComponent(i, c);
  return out;
}

export class TDCTLoaderPlugin {
  /**
   * options.streamBytes(bufferViewIndex): the bytes of a motion stream's bufferView to decode instead of the
   * parser's (a prefix, for progressive loading); used by loadTDCTProgressive.
   */
  constructor(parser, options = {}) {
    this.parser = parser;
    this.name = EXTENSION_NAME;
    this.options = options;
  }

  beforeRoot() {
    const parser = this.parser;
    const json = parser.json;
    if (!(json.extensionsUsed ?? []).includes(EXTENSION_NAME)) return null;
    // What was decoded, for getTDCTState(gltf): per primitive and per animation, with decode times.
    const state = { primitives: [], tracks: [], refine: (streamBytes) => this._refine(state, streamBytes) };
    this.state = state;
    states.set(parser, state);
    // Sampler accessors have no data of their own: loadAccessor is wrapped (GLTFLoader has no accessor hook) so
    // that the animations are built from the decoded tracks.
    const animationOf = new Map();
    (json.animations ?? []).forEach((animation, a) => {
      const ext = animation.extensions?.[EXTENSION_NAME];
      if (ext && Array.isArray(ext.accessors)) for (const i of ext.accessors) if (!animationOf.has(i)) animationOf.set(i, a);
    });
    if (animationOf.size > 0) {
      const loadAccessor = parser.loadAccessor.bind(parser);
      const decoded = new Map();
      let uses;
      parser.loadAccessor = (index) => {
        const a = animationOf.get(index);
        if (a === undefined) return loadAccessor(index);
        if (!decoded.has(a)) {
          uses ??= accessorUseCounts(json);
          const ext = json.animations[a].extensions[EXTENSION_NAME];
          decoded.set(a, Promise.all([TDCTDecoder.ready, parser.getDependency('bufferView', ext.bufferView)])
            .then(([, buffer]) => {
              const start = now();
              const values = decodeAnimationTracks(json, a, new Uint8Array(buffer), uses);
              this.state.tracks.push({ animation: a, bytes: buffer.byteLength, decodeMs: now() - start });
              return values;
            }));
        }
        return decoded.get(a).then((values) => {
          const def = json.accessors[index];
          return new BufferAttribute(values.get(index), COMPONENTS[def.type], false);
        });
      };
    }
    return TDCTDecoder.ready;
  }

  // Decodes a mesh's compressed primitives as part of loading the mesh, so that a bad stream rejects the mesh and
  // with it the load (onError), in every three.js release (an afterRoot rejection is lost in some older ones).
  loadMesh(meshIndex) {
    const parser = this.parser;
    const json = parser.json;
    const compressed = compressedPrimitives(json).filter((c) => c.mesh === meshIndex);
    if (compressed.length === 0 || !this.state) return null;  // not in extensionsUsed: not ours to decode
    return Promise.all([parser.loadMesh(meshIndex), TDCTDecoder.ready]).then(async ([group]) => {
      for (const c of compressed) {
        checkPrimitiveAccessors(json, c.def, c.where);
        const mesh = json.meshes[meshIndex].primitives.length === 1 ? group : group.children[c.primitive];
        if (!mesh?.geometry) throw new TDCTLoadError(`${EXTENSION_NAME}: ${c.where}: no geometry was built`);
        const record = await this._preparePrimitive(c, mesh.geometry);
        this.state.primitives.push(record);
        this._decode(record, await this._streamBytes(c.ext.bufferView));
      }
      return group;
    });
  }

  async _streamBytes(bufferView) {
    const prefix = this.options.streamBytes?.(bufferView);
    if (prefix) return prefix;
    return new Uint8Array(await this.parser.getDependency('bufferView', bufferView));
  }

  // Reads the header, the base values and the vertex order of a primitive: all a (re)decode needs.
  async _preparePrimitive(c, geometry) {
    const parser = this.parser;
    const json = parser.json;
    const header = await this._streamBytes(c.ext.bufferView);
    const read = readPrimitiveStream(c.where, c.def, c.ext, header);
    const V = read.info.vertexCount;
    const bases = [], itemSizes = [];
    for (const name of read.channels) {
      const attribute = geometry.attributes[ATTRIBUTE[name]];
      if (!attribute) throw new TDCTLoadError(`${EXTENSION_NAME}: ${c.where}: no base ${name}`);
      if (attribute.count !== V)
        throw new TDCTLoadError(`${EXTENSION_NAME}: ${c.where}: stream vertex count differs from the base ${name}`);
      bases.push(attributeFloats(attribute));
      itemSizes.push(attribute.itemSize);
    }
    // The coarser levels' index accessors (they have data of their own; the finest level is the primitive's).
    const accessorCount = json.accessors?.length ?? 0;
    const levelAccessors = Array.isArray(c.ext.lod?.indices) ? c.ext.lod.indices : [];
    const levelIndices = await Promise.all(levelAccessors.map((i, l) =>
      Number.isInteger(i) && i >= 0 && i < accessorCount
        ? (l === levelAccessors.length - 1 && geometry.index ? geometry.index : parser.getDependency('accessor', i))
        : null));
    const levels = primitiveLevels(c.where, c.def, c.ext, V, read.levelOrder, accessorCount,
                                   (l) => levelIndices[l].array);
    return {
      where: c.where, mesh: c.mesh, primitive: c.primitive, bufferView: c.ext.bufferView, geometry, read, bases,
      itemSizes, order: levels.order, vertexCounts: levels.vertexCounts,
      levelIndices: levels.vertexCounts.length ? levelIndices : [],
      layerByteOffsets: c.ext.layerByteOffsets ?? read.info.layerEndOffset, layerCount: read.info.layerCount,
      layersDecoded: 0, decodeMs: 0, bytes: 0,
    };
  }

  // Decodes the complete layers in `bytes` into the primitive's morph attributes (in place). A prefix without a
  // complete layer leaves them as they are (zero before the first decode).
  _decode(record, bytes) {
    record.bytes = bytes.byteLength;
    let available;
    try {
      available = TDCTDecoder.readInfo(bytes).layersAvailable;
    } catch (e) {
      throw new TDCTLoadError(`${EXTENSION_NAME}: ${record.where}: stream: ${e.message}`, e);
    }
    if (available === 0) {
      if (!this.options.streamBytes) {
        throw new TDCTLoadError(`${EXTENSION_NAME}: ${record.where}: stream: layer 0 is truncated`);
      }
      return;
    }
    const start = now();
    const { targets, layersDecoded } =
      decodePrimitiveTargets(record.where, record.read, bytes, record.bases, record.itemSizes, record.order);
    record.decodeMs = now() - start;
    const morph = record.geometry.morphAttributes;
    targets.forEach((target, t) => {
      for (const [name, values] of Object.entries(target)) {
        const attribute = morph[ATTRIBUTE[name]]?.[t];
        if (!attribute) continue;  // three.js keeps no tangent morph targets
        if (attribute.array.length !== values.length)
          throw new TDCTLoadError(`${EXTENSION_NAME}: ${record.where}: target ${t} ${name} has ${attribute.array.length} floats, the stream ${values.length}`);
        attribute.array.set(values);
        attribute.needsUpdate = true;
      }
    });
    record.layersDecoded = layersDecoded;
  }

  // Streams that streamBytes does not give (null) were complete at the first decode and stay as they are.
  _refine(state, streamBytes) {
    for (const record of state.primitives) {
      const bytes = streamBytes(record.bufferView);
      if (bytes) this._decode(record, bytes);
    }
  }
}

const rangeFetch = async (url, begin, end, init) => {
  const response = await fetch(url, { ...init, headers: { ...init?.headers, Range: `bytes=${begin}-${end - 1}` } });
  if (!response.ok) throw new TDCTLoadError(`${url}: HTTP ${response.status}`);
  return { status: response.status, bytes: new Uint8Array(await response.arrayBuffer()) };
};

/**
 * Loads a GLB progressively with HTTP Range requests: first the JSON, then everything but the motion streams plus
 * their first layer (layerByteOffsets), parsed at once; then each further layer, after which the morph targets are
 * re-decoded in place. `onUpdate(gltf, { layer, layers, bytes, total })` runs after the first parse and after each
 * refinement. Resolves with the gltf of the first parse and `done`, a promise of the last refinement. A server that
 * ignores Range (HTTP 200) or a .gltf gives an ordinary load. The loader needs no TDCTLoaderPlugin registered.
 */
export async function loadTDCTProgressive(loader, url, { onUpdate, fetchOptions } = {}) {
  const base = url.slice(0, url.lastIndexOf('/') + 1);
  const head = await rangeFetch(url, 0, 20, fetchOptions);
  const magic = String.fromCharCode(...head.bytes.subarray(0, 4));
  const parse = (buffer, options) => {
    const register = (parser) => new TDCTLoaderPlugin(parser, options);
    loader.register(register);
    try {
      return loader.parseAsync(buffer, base);
    } finally {
      loader.unregister(register);
    }
  };
  if (head.status !== 206 || magic !== 'glTF') {
    const whole = head.status === 206 ? (await rangeFetch(url, 0, Number.MAX_SAFE_INTEGER, fetchOptions)).bytes : head.bytes;
    const gltf = await parse(whole.buffer.slice(whole.byteOffset, whole.byteOffset + whole.byteLength), {});
    onUpdate?.(gltf, { layer: 0, layers: 1, bytes: whole.byteLength, total: whole.byteLength });
    return { gltf, done: Promise.resolve(gltf) };
  }
  const view = new DataView(head.bytes.buffer, head.bytes.byteOffset, 20);
  const total = view.getUint32(8, true), jsonLength = view.getUint32(12, true);
  if (view.getUint32(16, true) !== 0x4e4f534a || total < 20 + jsonLength)
    throw new TDCTLoadError(`${url}: not a GLB with a JSON chunk first`);
  const glb = new Uint8Array(total);
  glb.set(head.bytes);
  let have = 20;
  const fetchTo = async (end) => {
    if (end <= have) return;
    const part = await rangeFetch(url, have, end, fetchOptions);
    if (part.status !== 206 || part.bytes.byteLength !== end - have)
      throw new TDCTLoadError(`${url}: the server answered bytes ${have}-${end - 1} with ${part.bytes.byteLength} bytes`);
    glb.set(part.bytes, have);
    have = end;
  };
  await fetchTo(Math.min(total, 20 + jsonLength + 8));
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLength)));
  const binStart = 20 + jsonLength + 8;
  // Motion streams: [start, their layers' ends]; every other bufferView is needed whole at the first parse.
  const motion = new Map();
  for (const c of compressedPrimitives(json)) {
    const bv = json.bufferViews?.[c.ext.bufferView];
    if (bv && (bv.buffer ?? 0) === 0 && Array.isArray(c.ext.layerByteOffsets) && c.ext.layerByteOffsets.length)
      motion.set(c.ext.bufferView, { start: binStart + (bv.byteOffset ?? 0), length: bv.byteLength, ends: c.ext.layerByteOffsets });
  }
  let others = binStart;
  (json.bufferViews ?? []).forEach((bv, i) => {
    if (!motion.has(i) && (bv.buffer ?? 0) === 0) others = Math.max(others, binStart + (bv.byteOffset ?? 0) + bv.byteLength);
  });
  const layers = Math.max(1, ...[...motion.values()].map((m) => m.ends.length));
  const prefixEnd = (j) => {
    let end = others;
    for (const m of motion.values()) end = Math.max(end, m.start + m.ends[Math.min(j, m.ends.length - 1)]);
    return Math.min(end, total);
  };
  const streamBytes = (bufferView) => {
    const m = motion.get(bufferView);
    if (!m) return null;
    return glb.subarray(m.start, m.start + Math.max(0, Math.min(m.length, have - m.start)));
  };
  await fetchTo(layers === 1 ? total : prefixEnd(0));
  const gltf = await parse(glb.buffer, { streamBytes });
  onUpdate?.(gltf, { layer: 0, layers, bytes: have, total });
  const done = (async () => {
    const state = getTDCTState(gltf);
    for (let j = 1; j < layers; ++j) {
      await fetchTo(j === layers - 1 ? total : prefixEnd(j));
      state?.refine(streamBytes);
      onUpdate?.(gltf, { layer: j, layers, bytes: have, total });
    }
    return gltf;
  })();
  return { gltf, done };
}
