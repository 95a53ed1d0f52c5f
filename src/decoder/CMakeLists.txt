# The runtime decoder: C API (tdct_decoder.h), C/C++ standard library only, no exceptions or RTTI needed.
# Compiled once; the static library (target tdct_decoder) and, optionally, a shared one are made of the same
# objects.
include(GNUInstallDirs)
add_library(tdct_decoder_objects OBJECT tdct_decoder.cpp tdct_header.cpp tdct_tracks.cpp dct_basis.cpp)
target_compile_options(tdct_decoder_objects PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS} -fno-exceptions -fno-rtti)
set_target_properties(tdct_decoder_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(tdct_decoder STATIC $<TARGET_OBJECTS:tdct_decoder_objects>)
# In the build tree the whole folder is visible (the encoder shares tdct_format.h and tdct_syntax.h); an
# installed package has only the C API.
target_include_directories(tdct_decoder PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(tdct_decoder PROPERTIES EXPORT_NAME decoder LINKER_LANGUAGE CXX)
# The objects need nothing from the C++ runtime (no allocation, no static guards, no exceptions; checked by
# tests/decoder_package), only memset from libc and sqrt from libm: a C program links them with -lm.
target_link_libraries(tdct_decoder INTERFACE $<INSTALL_INTERFACE:m>)
add_library(gltf_tdct::decoder ALIAS tdct_decoder)
set(decoder_targets tdct_decoder)

option(TDCT_DECODER_SHARED "Also build the decoder as a shared library (libtdct_decoder.so)" ON)
if(TDCT_DECODER_SHARED)
  add_library(tdct_decoder_shared SHARED $<TARGET_OBJECTS:tdct_decoder_objects>)
  target_include_directories(tdct_decoder_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                        $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # Export the C API only; the C++ internals stay local.
  set(version_script ${PROJECT_SOURCE_DIR}/cmake/tdct_decoder.map)
  target_link_options(tdct_decoder_shared PRIVATE -Wl,--version-script=${version_script} -Wl,--as-needed)
  set_target_properties(tdct_decoder_shared PROPERTIES
    OUTPUT_NAME tdct_decoder EXPORT_NAME decoder_shared LINK_DEPENDS ${version_script}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  add_library(gltf_tdct::decoder_shared ALIAS tdct_decoder_shared)
  list(APPEND decoder_targets tdct_decoder_shared)
endif()

# `cmake --install <build> --component decoder` installs the runtime package gltf_tdct_decoder alone: the
# header, the libraries and a find_package() config with the targets gltf_tdct::decoder(_shared).
include(CMakePackageConfigHelpers)
set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/gltf_tdct_decoder)
install(TARGETS ${decoder_targets} EXPORT gltf_tdct_decoderTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT decoder
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT decoder NAMELINK_COMPONENT decoder
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT decoder)
install(FILES tdct_decoder.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT decoder)
install(EXPORT gltf_tdct_decoderTargets NAMESPACE gltf_tdct:: DESTINATION ${package_dir} COMPONENT decoder)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/gltf_tdct_decoderConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gltf_tdct_decoderConfig.cmake INSTALL_DESTINATION ${package_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gltf_tdct_decoderConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gltf_tdct_decoderConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/gltf_tdct_decoderConfigVersion.cmake
        DESTINATION ${package_dir} COMPONENT decoder)
