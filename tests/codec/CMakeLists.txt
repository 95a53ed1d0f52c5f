find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(test_codec
  test_dct.cpp test_range_coder.cpp test_segmentation.cpp test_codec_roundtrip.cpp test_stream_safety.cpp
  test_decoder_paths.cpp test_tracks.cpp test_quantisation_error.cpp test_parallel.cpp test_rate_distortion.cpp
  test_ranges.cpp)
target_link_libraries(test_codec PRIVATE tdct_encoder tdct_decoder tdct_testgen Eigen3::Eigen GTest::gtest_main)
target_compile_options(test_codec PRIVATE ${TDCT_FP_FLAGS})
gtest_discover_tests(test_codec DISCOVERY_TIMEOUT 60)
target_compile_definitions(test_codec PRIVATE TDCT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")

# The same golden streams decoded by several threads at once, with job-parallel reconstruction (issue 15); decoder
# only, so .ci/run's ThreadSanitizer build of it is cheap.
find_package(Threads REQUIRED)
add_executable(test_decode_threads test_decode_threads.cpp)
target_link_libraries(test_decode_threads PRIVATE tdct_decoder Threads::Threads)
target_compile_options(test_decode_threads PRIVATE ${TDCT_FP_FLAGS} ${TDCT_WARNINGS})
add_test(NAME decode_threads COMMAND test_decode_threads ${CMAKE_CURRENT_SOURCE_DIR}/golden)

# The multi-threaded encoder gives the same bytes for 1, 2 and 4 threads (motion and track streams); .ci/run runs it
# under ThreadSanitizer too.
add_executable(test_encode_threads test_encode_threads.cpp)
target_link_libraries(test_encode_threads PRIVATE tdct_encoder tdct_testgen Eigen3::Eigen GTest::gtest_main)
target_compile_options(test_encode_threads PRIVATE ${TDCT_FP_FLAGS})
add_test(NAME encode_threads COMMAND test_encode_threads --gtest_brief=1)
set_tests_properties(encode_threads PROPERTIES TIMEOUT 300)

# The static-table rANS coder and its token syntax (the entropy_coder = 1 prototype, src/decoder/rans_coder.md).
add_executable(test_rans test_rans.cpp)
target_link_libraries(test_rans PRIVATE tdct_encoder tdct_decoder GTest::gtest_main)
target_compile_options(test_rans PRIVATE ${TDCT_FP_FLAGS} ${TDCT_WARNINGS})
gtest_discover_tests(test_rans DISCOVERY_TIMEOUT 60)
