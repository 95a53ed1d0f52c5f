# Benchmark programs (not unit tests): rate, distortion and speed of the codec, see METRICS.md.
add_executable(tdct_bench_codec bench_codec.cpp)
target_link_libraries(tdct_bench_codec PRIVATE tdct_encoder tdct_decoder tdct_gltf tdct_testgen)
target_compile_options(tdct_bench_codec PRIVATE ${TDCT_WARNINGS})
# The shared corpus lives beside the repository; the program skips it (with a message) when absent.
target_compile_definitions(tdct_bench_codec PRIVATE TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")

# Smoke run on a small generated animation: exits non-zero if a stream fails to decode, an error is not
# finite, or the default preset misses its rmse target.
add_test(NAME bench_codec_quick
         COMMAND tdct_bench_codec --quick --only-generated --generated-vertices 1500 --generated-frames 40)
set_tests_properties(bench_codec_quick PROPERTIES TIMEOUT 60)

# Progressive decoding (issue 7): error per layer boundary and per byte prefix, cost of layering, decode time
# per layer count; writes tests/bench/results/progressive.md and progressive_<sequence>.svg.
add_executable(tdct_bench_progressive bench_progressive.cpp)
target_link_libraries(tdct_bench_progressive PRIVATE tdct_encoder tdct_decoder tdct_gltf tdct_testgen)
target_compile_options(tdct_bench_progressive PRIVATE ${TDCT_WARNINGS})
target_compile_definitions(tdct_bench_progressive PRIVATE TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus"
                           TDCT_BENCH_RESULTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/results")
# Smoke run on one small generated animation (prints only): fails on a rise of KG (the total squared error)
# between layer boundaries or a prefix that decodes differently from its last complete layer.
add_test(NAME bench_progressive_quick COMMAND tdct_bench_progressive --quick)
set_tests_properties(bench_progressive_quick PROPERTIES TIMEOUT 60)

# Decode speed, size, error and decoder memory of a TDCT stream vs gltfpack-style meshopt morph targets (int16 deltas,
# meshopt_encodeVertexBuffer), same input, same run; writes nothing unless --out (results/decode_vs_meshopt.md).
find_package(meshoptimizer CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
add_executable(tdct_bench_decode_vs_meshopt bench_decode_vs_meshopt.cpp)
target_link_libraries(tdct_bench_decode_vs_meshopt PRIVATE tdct_encoder tdct_decoder tdct_testgen tdct_gltf
                      meshoptimizer::meshoptimizer ZLIB::ZLIB)
target_compile_options(tdct_bench_decode_vs_meshopt PRIVATE ${TDCT_WARNINGS})
target_compile_definitions(tdct_bench_decode_vs_meshopt PRIVATE
                           TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
# Smoke run (1500 V x 40 F): both decoders must reproduce their inputs within their quantization error (ours: the
# encoder's reconstruction and its rmse target; meshopt: the int16 deltas exactly, every coordinate within step / 2).
add_test(NAME bench_decode_vs_meshopt_quick COMMAND tdct_bench_decode_vs_meshopt --quick
         --input ${CMAKE_SOURCE_DIR}/gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf)
set_tests_properties(bench_decode_vs_meshopt_quick PROPERTIES TIMEOUT 120)

# Levels of detail (issue 7): per level of compress --lod 3 (Draco): V, triangles, decode time ratio, vertex and
# surface error, cost of the level order, choice of collapses; writes tests/bench/results/lod.md and lod.svg.
add_executable(tdct_bench_lod bench_lod.cpp)
target_link_libraries(tdct_bench_lod PRIVATE tdct_convert tdct_encoder tdct_decoder tdct_gltf tdct_testgen)
target_compile_options(tdct_bench_lod PRIVATE ${TDCT_WARNINGS})
target_compile_definitions(tdct_bench_lod PRIVATE TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus"
                           TDCT_BENCH_RESULTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/results")
# Smoke run (small generated sequence, prints only): fails when a level does not decode or differs from the full decode.
add_test(NAME bench_lod_quick COMMAND tdct_bench_lod --quick)
set_tests_properties(bench_lod_quick PROPERTIES TIMEOUT 120)

# Encode speed (issue 14): gltf-tdct compress end to end (as a process) and per stage (CompressReport::stages),
# one thread and all, next to gltfpack -cc -af 0 in the same run; writes tests/bench/results/encode.md with --out.
add_executable(tdct_bench_encode bench_encode.cpp)
target_link_libraries(tdct_bench_encode PRIVATE tdct_convert tdct_gltf tdct_testgen)
target_compile_options(tdct_bench_encode PRIVATE ${TDCT_WARNINGS})
add_dependencies(tdct_bench_encode gltf-tdct)
target_compile_definitions(tdct_bench_encode PRIVATE TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus"
                           TDCT_BENCH_CLI="$<TARGET_FILE:gltf-tdct>"
                           TDCT_BENCH_GLTFPACK="${CMAKE_CURRENT_SOURCE_DIR}/competitors/node_modules/.bin/gltfpack")
# Smoke run (1500 V x 40 F, one run, no gltfpack): fails when a compress fails or -j 1 writes other bytes.
add_test(NAME bench_encode_quick COMMAND tdct_bench_encode --quick --work ${CMAKE_CURRENT_BINARY_DIR}/bench_encode_quick)
set_tests_properties(bench_encode_quick PROPERTIES TIMEOUT 120)

# Rate-control accuracy (issue 11): requested --target-error / --target-bpfv against what `gltf-tdct compare`
# measures on the small morph assets of the corpus (within 5 % / 10 % below, or a warning saying why not).
# tests/bench/rate_control_accuracy.sh GLTF_TDCT classic/cow.glb classic/horse-gallop.glb for the long ones.
add_test(NAME rate_control_accuracy COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rate_control_accuracy.sh $<TARGET_FILE:gltf-tdct>)
set_tests_properties(rate_control_accuracy PROPERTIES TIMEOUT 600)

# Entropy layer prototype: today's binary range decoder vs the static-table rANS coder (src/decoder/rans_coder.h)
# on the same symbols of real streams (Cow, Horse gallop, the Dance-sized generated input), one thread: speed and
# coded sizes; writes tests/bench/results/entropy_prototype.md with --out.
add_executable(tdct_bench_entropy bench_entropy.cpp)
target_link_libraries(tdct_bench_entropy PRIVATE tdct_encoder tdct_decoder tdct_gltf tdct_testgen)
target_compile_options(tdct_bench_entropy PRIVATE ${TDCT_WARNINGS})
target_compile_definitions(tdct_bench_entropy PRIVATE TDCT_BENCH_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
# Smoke run on a small generated animation: fails when the decoded symbols do not re-encode to the stream or the
# rANS decode differs from the binary one.
add_test(NAME bench_entropy_quick COMMAND tdct_bench_entropy --quick)
set_tests_properties(bench_entropy_quick PROPERTIES TIMEOUT 120)

# The residual quantisers at equal rmse (issue 11): the default's rate-distortion optimised quantisation against
# the dead-zone quantiser alone on every generated kind; writes tests/bench/results/quantiser.md with --out.
add_executable(tdct_bench_quantiser bench_quantiser.cpp)
target_link_libraries(tdct_bench_quantiser PRIVATE tdct_encoder tdct_decoder tdct_testgen)
target_compile_options(tdct_bench_quantiser PRIVATE ${TDCT_WARNINGS})
# Smoke run (800 V x 30 F): every stream meets its target and decodes as the encoder reported.
add_test(NAME bench_quantiser_quick COMMAND tdct_bench_quantiser --quick)
set_tests_properties(bench_quantiser_quick PROPERTIES TIMEOUT 60)
