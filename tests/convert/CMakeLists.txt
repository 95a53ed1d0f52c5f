find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(test_convert test_convert.cpp)
target_link_libraries(test_convert PRIVATE tdct_convert tdct_testgen GTest::gtest_main)
target_compile_definitions(test_convert PRIVATE
  TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus" TDCT_SAMPLES_DIR="${CMAKE_SOURCE_DIR}/gltf_samples")
gtest_discover_tests(test_convert DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)

# Every sample and corpus output passes the Khronos glTF-Validator with 0 errors and 0 warnings.
add_test(NAME validator_clean_outputs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/validate_outputs.sh $<TARGET_FILE:gltf-tdct> ${CMAKE_SOURCE_DIR})
set_tests_properties(validator_clean_outputs PROPERTIES TIMEOUT 1800)

# compress --bake-skin and import-pc2 (issue 6): exact bakes, corpus bounds, PC2 round trip and rejections.
add_executable(test_bake_pc2 test_bake_pc2.cpp)
target_link_libraries(test_bake_pc2 PRIVATE tdct_convert tdct_compare tdct_scene GTest::gtest_main)
target_compile_definitions(test_bake_pc2 PRIVATE
  TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus" TDCT_CLI="$<TARGET_FILE:gltf-tdct>")
add_dependencies(test_bake_pc2 gltf-tdct)
gtest_discover_tests(test_bake_pc2 DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Levels of detail (issue 7): MSFT_lod structure, level order with and without Draco, decompress --lod.
add_executable(test_lod test_lod.cpp)
target_link_libraries(test_lod PRIVATE tdct_convert GTest::gtest_main)
target_compile_definitions(test_lod PRIVATE TDCT_SAMPLES_DIR="${CMAKE_SOURCE_DIR}/gltf_samples")
gtest_discover_tests(test_lod DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Keyed animations (issue 6): sampler tracks coded per animation, vertex error as compare measures it, damaged streams.
add_executable(test_tracks_gltf test_tracks_gltf.cpp)
target_link_libraries(test_tracks_gltf PRIVATE tdct_convert tdct_compare GTest::gtest_main)
target_compile_definitions(test_tracks_gltf PRIVATE TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
gtest_discover_tests(test_tracks_gltf DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Every numeric option at the edges of its documented range (issue 15): the bounds work, values outside are refused
# with a message; options anywhere; the K used; the --json report.
add_test(NAME option_ranges
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_option_ranges.sh $<TARGET_FILE:gltf-tdct> ${CMAKE_SOURCE_DIR})
set_tests_properties(option_ranges PROPERTIES TIMEOUT 300)

# Odd but valid input (issue 15): a 100,000-node chain round trips, a skin over a 20,000-joint chain evaluates.
add_executable(test_hostile test_hostile.cpp)
target_link_libraries(test_hostile PRIVATE tdct_convert tdct_scene GTest::gtest_main)
gtest_discover_tests(test_hostile DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Whole files (issue 16): never larger than the input (per primitive, per animation, per file), shortest floats.
add_executable(test_whole_file test_whole_file.cpp)
target_link_libraries(test_whole_file PRIVATE tdct_convert tdct_compare GTest::gtest_main)
target_compile_definitions(test_whole_file PRIVATE TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
gtest_discover_tests(test_whole_file DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Output bytes are the contract (issue 14): samples, corpus files (skipped when absent, failing under CI) and the
# importers, against committed sha256 (same_bytes.sha256; --update regenerates it for a change that means to).
add_test(NAME convert_same_output_bytes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_same_bytes.sh $<TARGET_FILE:gltf-tdct> ${CMAKE_SOURCE_DIR})
set_tests_properties(convert_same_output_bytes PROPERTIES TIMEOUT 600)

# The compress pipeline's stages, the option policy, compress_document, serialize and metrics, without files.
add_executable(test_stages test_stages.cpp)
target_link_libraries(test_stages PRIVATE tdct_convert tdct_metrics GTest::gtest_main)
gtest_discover_tests(test_stages DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The command line (issue 14): help per command, several inputs with --out-dir and the worst exit status, --json
# keys with stage times, the progress line only on a terminal after a second, decompress --level and
# --max-stream-bytes with the deprecated spellings.
add_test(NAME convert_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.sh $<TARGET_FILE:gltf-tdct> ${CMAKE_SOURCE_DIR})
set_tests_properties(convert_cli PROPERTIES TIMEOUT 300)

# Repeated frames of vertex caches (repeated_frames.h): merged, shown the same, left alone where targets may be API.
add_executable(test_repeated_frames test_repeated_frames.cpp)
target_link_libraries(test_repeated_frames PRIVATE tdct_convert tdct_compare tdct_testgen GTest::gtest_main)
gtest_discover_tests(test_repeated_frames DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
