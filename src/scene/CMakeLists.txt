# The scene evaluator: vertex positions as a loader shows them (node hierarchy, samplers, morphs, skinning).
# It needs only the glTF layer; compare, the converter's track error control and skin baking all use it.
add_library(tdct_scene STATIC scene_evaluator.cpp)
target_include_directories(tdct_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tdct_scene PUBLIC tdct_gltf tdct_common)
target_compile_options(tdct_scene PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS})
