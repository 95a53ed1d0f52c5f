find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(test_codec
  test_dct.cpp test_range_coder.cpp test_segmentation.cpp test_codec_roundtrip.cpp test_stream_safety.cpp
  test_decoder_paths.cpp test_tracks.cpp test_quantisation_error.cpp test_parallel.cpp)
target_link_libraries(test_codec PRIVATE tdct_encoder tdct_decoder tdct_testgen Eigen3::Eigen GTest::gtest_main)
target_compile_options(test_codec PRIVATE ${TDCT_FP_FLAGS})
gtest_discover_tests(test_codec DISCOVERY_TIMEOUT 60)
target_compile_definitions(test_codec PRIVATE TDCT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
