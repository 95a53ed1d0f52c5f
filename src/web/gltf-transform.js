// gltf-tdct/gltf-transform: reads EXT_tdct_compression files into plain glTF-Transform documents.
//
//   import { NodeIO } from '@gltf-transform/core';
//   import { KHRDracoMeshCompression } from '@gltf-transform/extensions';
//   import draco3d from 'draco3dgltf';
//   import { EXTTdctCompression } from 'gltf-tdct/gltf-transform';
//   await EXTTdctCompression.ready;
//   const io = new NodeIO().registerExtensions([KHRDracoMeshCompression, EXTTdctCompression])
//     .registerDependencies({ 'draco3d.decoder': await draco3d.createDecoderModule() });
//   const document = await io.read('animated.glb');   // morph targets and sampler accessors hold their data
//
// Reading fills the morph-target accessors of every compressed primitive and the sampler accessors of every
// compressed animation with the float32 values `gltf-tdct decompress` writes, then removes the extension from the
// document: it is written back as plain glTF (writing EXT_tdct_compression is the converter's job).
import { Extension } from '@gltf-transform/core';
import { TDCTDecoder } from './decoder.js';
import {
  EXTENSION_NAME, DRACO_EXTENSION_NAME, TDCTLoadError, accessorUseCounts, checkPrimitiveAccessors,
  compressedPrimitives, decodeAnimationTracks, decodePrimitiveTargets, primitiveLevels, readPrimitiveStream,
} from './tdct_gltf.js';

export { TDCTLoadError };

// A base accessor's binary32 values, as the spec's Base values section gives them to the decoder: floats as stored,
// normalised integers (KHR_mesh_quantization) as glTF 2.0 section 3.11 converts them (float(q) / M, then max(., -1):
// Float32Array.from rounds the binary64 quotient to the correctly rounded binary32 one), other integers exactly.
const NORMALISED_MAX = { Int8Array: 127, Uint8Array: 255, Int16Array: 32767, Uint16Array: 65535 };
function baseFloats(accessor, array) {
  if (array instanceof Float32Array) return array;
  const max = NORMALISED_MAX[array.constructor.name];
  if (!accessor.getNormalized() || max === undefined) return Float32Array.from(array);
  return Float32Array.from(array, (q) => Math.max(q / max, -1));
}

export class EXTTdctCompression extends Extension {
  static EXTENSION_NAME = EXTENSION_NAME;
  extensionName = EXTENSION_NAME;
  /** Resolves when the wasm decoder is ready: await it before io.read(). */
  static ready = TDCTDecoder.ready;

  read(context) {
    if (typeof TDCTDecoder.decode !== 'function')
      throw new TDCTLoadError(`${EXTENSION_NAME}: the decoder is not ready: await EXTTdctCompression.ready before reading`);
    const json = context.jsonDoc.json;
    const accessors = context.accessors;
    const view = (i) => {
      const bytes = context.bufferViews[i];
      if (!bytes) throw new TDCTLoadError(`${EXTENSION_NAME}: bufferView ${i} is missing`);
      return bytes;
    };
    for (const c of compressedPrimitives(json)) {
      checkPrimitiveAccessors(json, c.def, c.where);
      const stream = view(c.ext.bufferView);
      const read = readPrimitiveStream(c.where, c.def, c.ext, stream);
      const bases = [], itemSizes = [];
      for (const name of read.channels) {
        const accessor = accessors[c.def.attributes[name]];
        const array = accessor.getArray();
        if (!array) {
          const draco = c.def.extensions[DRACO_EXTENSION_NAME] !== undefined;
          throw new TDCTLoadError(`${EXTENSION_NAME}: ${c.where}: base ${name} has no data` +
                                  (draco ? ': register KHRDracoMeshCompression and its draco3d.decoder' : ''));
        }
        bases.push(baseFloats(accessor, array));
        itemSizes.push(accessor.getElementSize());
      }
      const levels = primitiveLevels(c.where, c.def, c.ext, read.info.vertexCount, read.levelOrder, accessors.length,
                                     (l) => accessors[c.ext.lod.indices[l]].getArray() ?? []);
      const { targets } = decodePrimitiveTargets(c.where, read, stream, bases, itemSizes, levels.order);
      targets.forEach((target, t) => {
        for (const [name, values] of Object.entries(target)) {
          const index = c.def.targets[t][name];
          if (index !== undefined) accessors[index].setArray(values);
        }
      });
    }
    const uses = accessorUseCounts(json);
    (json.animations ?? []).forEach((animation, a) => {
      if (!animation.extensions?.[EXTENSION_NAME]) return;
      const ext = animation.extensions[EXTENSION_NAME];
      const values = decodeAnimationTracks(json, a, Number.isInteger(ext.bufferView) ? view(ext.bufferView) : null, uses);
      for (const [index, array] of values) accessors[index].setArray(array);
    });
    // The document now holds plain data: nothing of this extension is left to write.
    this.dispose();
    return this;
  }

  write(context) {
    return this;
  }
}
