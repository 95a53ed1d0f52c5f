// Types of gltf-tdct/gltf-transform.
import { Extension, ReaderContext, WriterContext } from '@gltf-transform/core';

/** A read failure caused by EXT_tdct_compression data; the message names the glTF object. */
export declare class TDCTLoadError extends Error {}

/** Reads EXT_tdct_compression files into plain documents (NodeIO.registerExtensions([EXTTdctCompression])). */
export declare class EXTTdctCompression extends Extension {
  static readonly EXTENSION_NAME: 'EXT_tdct_compression';
  readonly extensionName: 'EXT_tdct_compression';
  /** Resolves when the wasm decoder is ready: await it before reading. */
  static readonly ready: Promise<void>;
  read(context: ReaderContext): this;
  write(context: WriterContext): this;
}
