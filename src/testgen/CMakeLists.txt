# Deterministic synthetic mesh animations for tests and benchmarks, and the tdct-animgen tool.
add_library(tdct_testgen STATIC animation_generator.cpp sequence_file.cpp)
target_link_libraries(tdct_testgen PUBLIC tdct_common)
# The FP flags keep the output bit-identical across compilers (no FMA contraction).
target_compile_options(tdct_testgen PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS})

add_executable(tdct-animgen animgen_main.cpp)
target_link_libraries(tdct-animgen PRIVATE tdct_testgen tdct_gltf)
target_compile_options(tdct-animgen PRIVATE ${TDCT_WARNINGS})
