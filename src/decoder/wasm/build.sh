#!/usr/bin/env bash
# Builds the runtime decoder for WebAssembly with Debian's emscripten: a standalone, dependency-free
# tdct_decoder.wasm (exports tdct_read_info, tdct_decode, tdct_decode_scratch_size, tdct_decode_parallel,
# tdct_result_string, the keyed-track functions tdct_stream_type, tdct_read_tracks_info, tdct_read_track_infos,
# tdct_decode_tracks, and malloc, free; one import,
# env.emscripten_notify_memory_growth) loaded by tdct_decoder.js.
#   src/decoder/wasm/build.sh [OUT_DIR]     (default: build-wasm/)
# OUT_DIR receives tdct_decoder.wasm, tdct_decoder.js and tdct_decoder.d.ts: the files a web app ships.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
decoder="$(dirname "$here")"
out="$(mkdir -p "${1:-build-wasm}" && cd "${1:-build-wasm}" && pwd)"
# Debian's emscripten needs its node modules (acorn) on NODE_PATH; EM_CACHE stays unset (TOOLCHAIN.md).
export NODE_PATH="${NODE_PATH:+$NODE_PATH:}/usr/share/nodejs"
# Same arithmetic as the native build (bit-exact output: no FMA contraction), no exceptions, no RTTI.
flags=(-O3 -ffp-contract=off -fno-fast-math -fno-exceptions -fno-rtti)
emcc -fsyntax-only -I"$decoder" "$here/wasm_abi_check.c"  # the struct offsets tdct_decoder.js relies on
em++ -std=c++17 "${flags[@]}" -I"$decoder" \
  "$decoder/tdct_decoder.cpp" "$decoder/tdct_header.cpp" "$decoder/tdct_tracks.cpp" "$decoder/dct_basis.cpp" \
  --no-entry -sSTANDALONE_WASM=1 -sALLOW_MEMORY_GROWTH=1 -sFILESYSTEM=0 \
  -sEXPORTED_FUNCTIONS=_tdct_read_info,_tdct_decode,_tdct_decode_scratch_size,_tdct_decode_parallel,_tdct_result_string,_tdct_stream_type,_tdct_read_tracks_info,_tdct_read_track_infos,_tdct_decode_tracks,_malloc,_free \
  -o "$out/tdct_decoder.wasm"
cp "$here/tdct_decoder.js" "$here/tdct_decoder.d.ts" "$out/"
echo "$out/tdct_decoder.wasm: $(stat -c %s "$out/tdct_decoder.wasm") bytes"
