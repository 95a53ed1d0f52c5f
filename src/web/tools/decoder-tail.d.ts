
/** The shared instance of the embedded decoder: its methods are present once `ready` has resolved. */
export declare const TDCTDecoder: Partial<TdctDecoder> & {
  /** Resolves when the embedded wasm module is instantiated. */
  readonly ready: Promise<void>;
  /** Whether this environment has WebAssembly at all. */
  readonly supported: boolean;
};
/** Same as TDCTDecoder.ready. */
export declare const ready: Promise<void>;
