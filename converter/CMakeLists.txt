add_executable(gltf-tdct main.cpp)
target_link_libraries(gltf-tdct PRIVATE tdct_convert tdct_compare)
target_compile_options(gltf-tdct PRIVATE ${TDCT_WARNINGS})
