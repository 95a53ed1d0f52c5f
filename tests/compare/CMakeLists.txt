find_package(GTest REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
include(GoogleTest)
add_executable(test_compare test_compare.cpp)
target_link_libraries(test_compare PRIVATE tdct_compare tdct_testgen meshoptimizer::meshoptimizer GTest::gtest_main)
target_compile_options(test_compare PRIVATE ${TDCT_WARNINGS})
# The shared corpus lives beside the repository; tests skip when it is absent.
target_compile_definitions(test_compare PRIVATE TDCT_CORPUS_DIR="${CMAKE_SOURCE_DIR}/../shared/corpus")
gtest_discover_tests(test_compare DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
