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
