// What a TypeScript user of gltf-tdct writes: it must type-check against the package's .d.ts files.
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { NodeIO } from '@gltf-transform/core';
import {
  TDCTDecoder, ready, createTdctDecoder, TdctError, TDCT_ERROR_CORRUPT, type TdctStreamInfo,
} from 'gltf-tdct/decoder';
import { TDCTLoaderPlugin, getTDCTState, loadTDCTProgressive, TDCTLoadError } from 'gltf-tdct/three';
import { EXTTdctCompression } from 'gltf-tdct/gltf-transform';

export async function useDecoder(stream: Uint8Array, base: Float32Array): Promise<number> {
  await ready;
  await TDCTDecoder.ready;
  const info: TdctStreamInfo = TDCTDecoder.readInfo!(stream);
  const deltas: Float32Array = TDCTDecoder.decode!(stream, base, { firstFrame: 1, outputDeltas: true });
  const channels: Float32Array[] = (await createTdctDecoder()).decode(stream, [base], { maxLayers: 1 });
  const tracks = TDCTDecoder.decodeTracks!(stream).values.map((v) => v.length);
  try {
    TDCTDecoder.decode!(stream.subarray(0, 10), base);
  } catch (e) {
    if (e instanceof TdctError && e.code === TDCT_ERROR_CORRUPT) return -1;
  }
  return info.layerCount + deltas.length + channels.length + tracks.length;
}

export async function useThree(url: string): Promise<number> {
  const loader = new GLTFLoader().register((parser) => new TDCTLoaderPlugin(parser));
  const gltf = await loader.loadAsync(url);
  const state = getTDCTState(gltf);
  for (const p of state?.primitives ?? []) if (p.levelIndices.length > 1) p.geometry.setIndex(p.levelIndices[0]);
  const { done } = await loadTDCTProgressive(loader, url, { onUpdate: (_g, u) => console.log(u.layer, u.layers, u.bytes, u.total) });
  await done;
  const error: Error = new TDCTLoadError('x');
  return (state?.primitives.length ?? 0) + (state?.tracks.length ?? 0) + error.message.length;
}

export async function useGltfTransform(path: string): Promise<number> {
  await EXTTdctCompression.ready;
  const document = await new NodeIO().registerExtensions([EXTTdctCompression]).read(path);
  return document.getRoot().listMeshes().length;
}
