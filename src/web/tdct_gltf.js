// The engine-independent half of loading EXT_tdct_compression: checks the extension objects as the spec requires,
// computes the stream's vertex order (level order, lod), decodes morph-target displacements in the primitive's
// vertex order and keyed sampler tracks, exactly as `gltf-tdct decompress` does (src/convert/decompress.cpp,
// compress_tracks.cpp decode_animation_tracks). Used by the three.js plugin (three.js) and the glTF-Transform
// extension (gltf-transform.js); it knows nothing of either.
import { TDCTDecoder, TDCT_TRACK_TIMES, TDCT_TRACK_VALUES, TDCT_TRACK_QUATERNIONS } from './decoder.js';

export const EXTENSION_NAME = 'EXT_tdct_compression';
export const DRACO_EXTENSION_NAME = 'KHR_draco_mesh_compression';
const FLAG_LEVEL_ORDER = 0x02;  // stream header byte 7 (tdct_format.h kFlagLevelOrder)
const CHANNEL_TYPES = { POSITION: 0, NORMAL: 1, TANGENT: 2 };
const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };

/** Every failure of this module: names the glTF object and what is wrong with it. */
export class TDCTLoadError extends Error {
  constructor(message, cause) {
    super(message, cause ? { cause } : undefined);
    this.name = 'TDCTLoadError';
  }
}

const fail = (where, what, cause) => {
  throw new TDCTLoadError(`${EXTENSION_NAME}: ${where}: ${what}${cause ? `: ${cause.message}` : ''}`, cause);
};
const isIndex = (v, size) => Number.isInteger(v) && v >= 0 && v < size;

/**
 * The stream vertex order of a primitive (stream vertex s is base vertex order[s]) and its levels of detail.
 * `coarseIndices(l)` returns the index array of level l < L - 1 (the level's accessor `ext.lod.indices[l]`).
 */
export function primitiveLevels(where, primitive, ext, vertexCount, levelOrderStream, accessorCount, coarseIndices) {
  const levels = { vertexCounts: [], accessors: [], order: null };
  if (ext.lod !== undefined) {
    const counts = ext.lod?.vertexCounts, indices = ext.lod?.indices;
    if (!Array.isArray(counts) || !Array.isArray(indices) || counts.length === 0 || counts.length !== indices.length)
      fail(where, 'lod: vertexCounts and indices differ in length');
    counts.forEach((n, l) => {
      if (!Number.isInteger(n) || n <= 0 || n > vertexCount || (l > 0 && n <= counts[l - 1]) ||
          !isIndex(indices[l], accessorCount))
        fail(where, `lod: invalid level ${l}`);
    });
    if (counts.at(-1) !== vertexCount || primitive.indices !== indices.at(-1))
      fail(where, 'lod: the finest level is not the whole primitive');
    levels.vertexCounts = counts.slice();
    levels.accessors = indices.slice();
  }
  if (!levelOrderStream) return levels;
  if (levels.accessors.length === 0) fail(where, 'a level-order stream without lod');
  // lambda(v): the coarsest level that references v (finer levels first, so coarser ones overwrite).
  const finest = levels.accessors.length - 1;
  const level = new Uint32Array(vertexCount).fill(finest);
  for (let l = finest; l-- > 0;) {
    for (const v of coarseIndices(l)) {
      if (v >= vertexCount) fail(where, `lod: level ${l} references vertex ${v} of ${vertexCount}`);
      level[v] = l;
    }
  }
  const order = new Uint32Array(vertexCount);
  let n = 0;
  for (let l = 0; l <= finest; ++l) {
    for (let v = 0; v < vertexCount; ++v) if (level[v] === l) order[n++] = v;
    if (n !== levels.vertexCounts[l]) fail(where, 'lod: vertexCounts do not match the levels\' indices');
  }
  levels.order = order;
  return levels;
}

/**
 * Reads and checks a primitive's extension against its stream header. `stream`: the bufferView bytes (or a prefix).
 * Returns { info, channels, frameTargets, levelOrder }.
 */
export function readPrimitiveStream(where, primitive, ext, stream) {
  let info;
  try {
    info = TDCTDecoder.readInfo(stream);
  } catch (e) {
    fail(where, 'stream', e);
  }
  const channels = ext.channels, frameTargets = ext.frameTargets;
  const targetCount = Array.isArray(primitive.targets) ? primitive.targets.length : 0;
  if (!Array.isArray(channels) || !Array.isArray(frameTargets) || channels.length !== info.channelCount ||
      frameTargets.length + 1 !== info.frameCount || targetCount + 1 !== info.frameCount)
    fail(where, 'channels/frameTargets do not match the stream');
  const seen = new Uint8Array(targetCount);
  for (const t of frameTargets) {
    if (!isIndex(t, targetCount) || seen[t]) fail(where, 'frameTargets is not a permutation of the targets');
    seen[t] = 1;
  }
  channels.forEach((name, c) => {
    if (CHANNEL_TYPES[name] !== info.channelType[c]) fail(where, `channel ${name} does not match the stream`);
    if (primitive.attributes?.[name] === undefined) fail(where, `no base ${name}`);
  });
  return { info, channels, frameTargets, levelOrder: stream.byteLength > 7 && (stream[7] & FLAG_LEVEL_ORDER) !== 0 };
}

/**
 * Decodes a primitive's morph-target displacements. `bases[c]`: channel c's base attribute values in base vertex
 * order (Float32Array, vertexCount x itemSize, itemSize 3 or 4 for TANGENT); `order`: stream vertex -> base vertex
 * (null: identity). `maxLayers` 0 decodes every complete layer in `stream`.
 * Returns { layersDecoded, targets: targets[frameTargets[f - 1]][channel name] = Float32Array(V x 3) }.
 */
export function decodePrimitiveTargets(where, read, stream, bases, itemSizes, order, maxLayers = 0) {
  const { info, channels, frameTargets } = read;
  const V = info.vertexCount, F = info.frameCount;
  const streamBases = bases.map((values, c) => {
    const k = itemSizes[c];
    if (values.length !== V * k) fail(where, `stream vertex count differs from the base ${channels[c]}`);
    const out = new Float32Array(V * 3);
    for (let s = 0; s < V; ++s) {
      const v = order ? order[s] : s;
      out[3 * s] = values[k * v];
      out[3 * s + 1] = values[k * v + 1];
      out[3 * s + 2] = values[k * v + 2];
    }
    return out;
  });
  const targets = frameTargets.map(() => ({}));
  let layersDecoded = Math.min(TDCTDecoder.readInfo(stream).layersAvailable, maxLayers || Infinity);
  if (F > 1) {
    let frames;
    try {
      frames = TDCTDecoder.decode(stream, streamBases,
                                  { firstFrame: 1, frameCount: F - 1, outputDeltas: true, maxLayers });
    } catch (e) {
      fail(where, 'stream', e);
    }
    for (let f = 1; f < F; ++f) {
      const target = {};
      channels.forEach((name, c) => {
        const values = frames[c].subarray((f - 1) * V * 3, f * V * 3);
        if (!order) {
          target[name] = values.slice();
          return;
        }
        const scattered = new Float32Array(V * 3);
        for (let s = 0; s < V; ++s) {
          const v = order[s];
          scattered[3 * v] = values[3 * s];
          scattered[3 * v + 1] = values[3 * s + 1];
          scattered[3 * v + 2] = values[3 * s + 2];
        }
        target[name] = scattered;
      });
      targets[frameTargets[f - 1]] = target;
    }
  }
  return { layersDecoded, layerCount: info.layerCount, targets };
}

/** How many references the asset makes to each accessor (gltf_util.cpp accessor_use_counts). */
export function accessorUseCounts(json) {
  const uses = new Array(json.accessors?.length ?? 0).fill(0);
  const use = (i) => { if (isIndex(i, uses.length)) uses[i]++; };
  for (const mesh of json.meshes ?? []) {
    for (const prim of mesh.primitives ?? []) {
      Object.values(prim.attributes ?? {}).forEach(use);
      if (prim.indices !== undefined) use(prim.indices);
      for (const t of prim.targets ?? []) Object.values(t).forEach(use);
    }
  }
  for (const skin of json.skins ?? []) if (skin.inverseBindMatrices !== undefined) use(skin.inverseBindMatrices);
  for (const anim of json.animations ?? []) {
    for (const s of anim.samplers ?? []) {
      if (s.input !== undefined) use(s.input);
      if (s.output !== undefined) use(s.output);
    }
  }
  return uses;
}

/**
 * Decodes the keyed-track stream of animation `a` (`stream`: its whole bufferView) after the checks of the spec's
 * "Listed accessors" and "Loading" rules. Returns a Map: accessor index -> Float32Array of its values.
 */
export function decodeAnimationTracks(json, a, stream, uses = accessorUseCounts(json)) {
  const where = `animations[${a}]`;
  const animation = json.animations[a];
  const ext = animation.extensions[EXTENSION_NAME];
  if (typeof ext !== 'object' || !Array.isArray(ext.accessors) || !Number.isInteger(ext.bufferView))
    fail(where, 'malformed extension object');
  let header, decoded;
  try {
    header = TDCTDecoder.readTracksInfo(stream);
  } catch (e) {
    fail(where, 'track stream', e);
  }
  if (header.info.trackCount !== ext.accessors.length)
    fail(where, `the track stream holds ${header.info.trackCount} tracks, the extension lists ${ext.accessors.length}`);
  // The role of every sampler accessor of this animation (compress_tracks.cpp sampler_roles).
  const samplers = animation.samplers ?? [];
  const paths = samplers.map(() => new Set());
  for (const c of animation.channels ?? []) if (isIndex(c.sampler, samplers.length)) paths[c.sampler].add(c.target?.path ?? '');
  const roles = new Map();
  const role = (i) => roles.get(i) ?? roles.set(i, { inputs: 0, outputs: 0, paths: new Set(), interpolations: new Set() }).get(i);
  samplers.forEach((s, i) => {
    if (s.input !== undefined) role(s.input).inputs++;
    if (s.output !== undefined) {
      const r = role(s.output);
      r.outputs++;
      paths[i].forEach((p) => r.paths.add(p));
      r.interpolations.add(s.interpolation ?? 'LINEAR');
    }
  });
  const accessorCount = json.accessors?.length ?? 0;
  const listed = new Set();
  ext.accessors.forEach((index, i) => {
    if (!isIndex(index, accessorCount)) fail(where, 'accessor index out of range');
    const which = `accessor ${index} (track ${i})`;
    if (listed.has(index)) fail(where, `${which} is listed twice`);
    listed.add(index);
    const r = roles.get(index);
    if (!r || (r.inputs > 0) === (r.outputs > 0) || r.inputs + r.outputs !== uses[index])
      fail(where, `${which} is not a sampler input or output of this animation alone`);
    const acc = json.accessors[index];
    if (acc.bufferView !== undefined || acc.sparse !== undefined) fail(where, `${which} has data of its own`);
    const rotation = r.paths.size === 1 && r.paths.has('rotation');
    const kind = r.inputs ? TDCT_TRACK_TIMES : rotation ? TDCT_TRACK_QUATERNIONS : TDCT_TRACK_VALUES;
    const groups = r.outputs && r.interpolations.has('CUBICSPLINE') ? 3 : 1;
    const t = header.tracks[i];
    if (t.kind !== kind || t.groups !== groups || (r.outputs && r.interpolations.size !== 1))
      fail(where, `${which}: the track's kind or groups do not match the accessor's role`);
    const expected = (acc.count ?? 0) * (COMPONENTS[acc.type ?? 'SCALAR'] ?? 0);
    if (t.valueCount !== expected)
      fail(where, `track ${i} has ${t.valueCount} values, accessor ${index} needs ${expected}`);
  });
  try {
    decoded = TDCTDecoder.decodeTracks(stream);
  } catch (e) {
    fail(where, 'track stream', e);
  }
  return new Map(ext.accessors.map((index, i) => [index, decoded.values[i]]));
}

/** The primitives that carry the extension: [{ mesh, primitive, where, def, ext }]. */
export function compressedPrimitives(json) {
  const out = [];
  (json.meshes ?? []).forEach((mesh, m) => (mesh.primitives ?? []).forEach((def, p) => {
    const ext = def.extensions?.[EXTENSION_NAME];
    if (ext) out.push({ mesh: m, primitive: p, where: `meshes[${m}].primitives[${p}]`, def, ext });
  }));
  return out;
}

/** Checks that a primitive's accessor references exist (gltf_util.cpp check_primitive_accessors). */
export function checkPrimitiveAccessors(json, def, where) {
  const count = json.accessors?.length ?? 0;
  const check = (v, what) => { if (!isIndex(v, count)) fail(where, `${what} names a missing accessor`); };
  for (const [name, v] of Object.entries(def.attributes ?? {})) check(v, `attribute ${name}`);
  if (def.indices !== undefined) check(def.indices, 'indices');
  for (const t of def.targets ?? []) {
    if (typeof t !== 'object' || t === null) fail(where, 'a morph target is not an object');
    for (const [name, v] of Object.entries(t)) check(v, `morph target ${name}`);
  }
  const ext = def.extensions[EXTENSION_NAME];
  if (!Number.isInteger(ext.bufferView) || !isIndex(ext.bufferView, json.bufferViews?.length ?? 0))
    fail(where, 'bufferView out of range');
}
