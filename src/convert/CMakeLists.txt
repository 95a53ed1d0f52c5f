# compress / decompress / info on glTF files: the product's operations, called by converter/ and the tests.
add_library(tdct_convert STATIC compress.cpp primitive_stages.cpp compress_tracks.cpp share_key_times.cpp repeated_frames.cpp error_split.cpp decompress.cpp gltf_util.cpp bake_skin.cpp import_pc2.cpp)
target_include_directories(tdct_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(meshoptimizer CONFIG REQUIRED)
target_link_libraries(tdct_convert PUBLIC tdct_gltf tdct_encoder tdct_decoder PRIVATE tdct_scene meshoptimizer::meshoptimizer)
target_compile_options(tdct_convert PRIVATE ${TDCT_WARNINGS})
# Levels of detail (issue 7): simplification, level order, MSFT_lod.
target_sources(tdct_convert PRIVATE lod.cpp)
