# libFuzzer targets (clang only). Configure a separate build with
#   cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DTDCT_FUZZ=ON \
#         -DCMAKE_C_FLAGS=-fsanitize=fuzzer-no-link,address,undefined \
#         -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined
# (the flags instrument the libraries too, so the fuzzer sees coverage inside the decoder); tests/fuzz/run_fuzzers.sh
# does all of it. The corpus check that every must_fail/ stream is rejected is a regular test (tests/CMakeLists.txt).
option(TDCT_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TDCT_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(WARNING "CMAKE_CXX_FLAGS lacks -fsanitize=fuzzer-no-link: the libraries are not coverage-instrumented")
endif()

set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)

add_executable(fuzz_stream_decoder fuzz_stream_decoder.cpp)
target_link_libraries(fuzz_stream_decoder PRIVATE tdct_decoder)

add_executable(fuzz_track_decoder fuzz_track_decoder.cpp)
target_link_libraries(fuzz_track_decoder PRIVATE tdct_decoder)

add_executable(fuzz_gltf_decompress fuzz_gltf_decompress.cpp)
target_link_libraries(fuzz_gltf_decompress PRIVATE tdct_convert)

# The compress path (issue 15): glTF JSON + binary with structure-aware mutations.
add_executable(fuzz_gltf_compress fuzz_gltf_compress.cpp)
target_link_libraries(fuzz_gltf_compress PRIVATE tdct_convert)

foreach(fuzzer fuzz_stream_decoder fuzz_track_decoder fuzz_gltf_decompress fuzz_gltf_compress)
  target_compile_options(${fuzzer} PRIVATE ${fuzz_flags} ${TDCT_FP_FLAGS})
  target_link_options(${fuzzer} PRIVATE ${fuzz_flags})
endforeach()

# Writes the seed corpus of the stream fuzzer (committed under corpus/stream).
add_executable(make_seed_corpus make_seed_corpus.cpp)
target_link_libraries(make_seed_corpus PRIVATE tdct_encoder tdct_testgen)
target_compile_options(make_seed_corpus PRIVATE ${TDCT_FP_FLAGS})

# Writes the track fuzzer's seed corpus (corpus/tracks) and the track must-fail streams whose descriptors break
# the format's limits (must_fail/tracks_*.tdct); the header-level track must-fail streams are make_must_fail.py's.
add_executable(make_track_corpus make_track_corpus.cpp)
target_link_libraries(make_track_corpus PRIVATE tdct_encoder tdct_decoder)
target_compile_options(make_track_corpus PRIVATE ${TDCT_FP_FLAGS})
