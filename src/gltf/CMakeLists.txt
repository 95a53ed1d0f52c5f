# The glTF layer: a verbatim JSON document model, accessor I/O, the Draco mesh codec and the
# morph-sequence writer. Uses only Draco's core codec (never draco/io), see docs/TOOLCHAIN.md.
find_package(draco CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_library(tdct_gltf
  document.cpp
  json_number.cpp
  accessor.cpp
  validate.cpp
  draco_codec.cpp
  morph_sequence_writer.cpp)
target_include_directories(tdct_gltf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(tdct_gltf
  PUBLIC tdct_common nlohmann_json::nlohmann_json
  PRIVATE draco::draco Eigen3::Eigen)
# Draco's headers live in /usr/include, a system directory, so our warnings do not reach them.
target_compile_options(tdct_gltf PRIVATE ${TDCT_WARNINGS})
