add_subdirectory(gltf)
add_subdirectory(testgen)
add_subdirectory(codec)
add_subdirectory(bench)
add_subdirectory(spec)
add_subdirectory(convert)

# The installed runtime decoder package (cmake --install --component decoder), used by a C-only program.
# Not under the sanitizers: the consumer is linked by the plain C compiler.
if(NOT TDCT_SANITIZE)
  add_test(NAME decoder_package
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/decoder_package
            -DC_COMPILER=${CMAKE_C_COMPILER} -DGENERATOR=${CMAKE_GENERATOR} -DNM=${CMAKE_NM}
            -DREADELF=${CMAKE_READELF} -DGOLDEN_DIR=${CMAKE_CURRENT_SOURCE_DIR}/codec/golden
            -P ${CMAKE_CURRENT_SOURCE_DIR}/decoder_package/package_test.cmake)
endif()
add_subdirectory(compare)
