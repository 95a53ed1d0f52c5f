# gltf-tdct compare: evaluates two glTF files' animated vertex positions and measures their difference.
find_package(meshoptimizer CONFIG REQUIRED)
add_library(tdct_compare STATIC compare.cpp vertex_matching.cpp meshopt_buffers.cpp)
target_include_directories(tdct_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tdct_compare PUBLIC tdct_convert tdct_scene tdct_metrics PRIVATE meshoptimizer::meshoptimizer)
target_compile_options(tdct_compare PRIVATE ${TDCT_WARNINGS})
