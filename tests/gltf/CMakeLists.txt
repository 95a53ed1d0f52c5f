find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(test_gltf
  document_test.cpp
  accessor_test.cpp
  draco_codec_test.cpp
  json_number_test.cpp
  morph_sequence_test.cpp
  validate_test.cpp)
target_link_libraries(test_gltf PRIVATE tdct_gltf GTest::gtest GTest::gtest_main)
target_compile_options(test_gltf PRIVATE ${TDCT_WARNINGS})
# The shared corpus lives beside the repository; tests skip when it is absent.
target_compile_definitions(test_gltf PRIVATE TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
gtest_discover_tests(test_gltf)
