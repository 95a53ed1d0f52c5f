find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(test_testgen test_animation_generator.cpp)
target_link_libraries(test_testgen PRIVATE tdct_testgen Eigen3::Eigen GTest::gtest GTest::gtest_main)
target_compile_options(test_testgen PRIVATE ${TDCT_WARNINGS})
gtest_discover_tests(test_testgen)
