#!/usr/bin/env bash
# Builds the libFuzzer targets (clang 14, ASan + UBSan, coverage-instrumented libraries) in BUILD_DIR and runs each
# for SECONDS seconds from its committed seed corpus; fails on any crash, leak, timeout or out-of-memory.
#   tests/fuzz/run_fuzzers.sh [SECONDS=60] [BUILD_DIR=build-fuzz]
# Findings are written to BUILD_DIR/fuzz-artifacts/; new corpus entries stay in BUILD_DIR, not in the tree.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-60}"
build="${2:-build-fuzz}"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DTDCT_FUZZ=ON -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags"
cmake --build "$build" -j"$(nproc)" --target fuzz_stream_decoder fuzz_track_decoder fuzz_gltf_decompress \
  fuzz_gltf_compress
artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
run() {
  local fuzzer="$1"; shift
  local work="$build/fuzz-corpus/$fuzzer"
  mkdir -p "$work"
  echo "== $fuzzer: ${seconds}s"
  "$build/tests/fuzz/$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2560 -print_final_stats=1 \
    -artifact_prefix="$artifacts/$fuzzer-" "$work" "$@"
}
run fuzz_stream_decoder tests/fuzz/corpus/stream tests/fuzz/must_fail
run fuzz_track_decoder tests/fuzz/corpus/tracks tests/fuzz/must_fail
run fuzz_gltf_decompress tests/fuzz/corpus/gltf
# The compress path: seeded with the valid and malformed glTF files of must_fail_gltf and the sample glbs.
run fuzz_gltf_compress tests/fuzz/corpus/gltf_compress tests/fuzz/must_fail_gltf
