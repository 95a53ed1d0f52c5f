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

# Stream corpora: every tests/fuzz/must_fail stream is rejected, every fuzzer seed (mesh motion and keyed-track
# streams) decodes.
add_executable(check_stream_corpus fuzz/check_stream_corpus.cpp)
target_link_libraries(check_stream_corpus PRIVATE tdct_decoder)
add_test(NAME stream_corpus COMMAND check_stream_corpus ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/must_fail
                                    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/stream
                                    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/tracks)
# Malformed glTF files (tests/fuzz/must_fail_gltf, written by make_must_fail_gltf.py): compress, decompress, info
# and compare each refuse every one with its exit code and a message naming the object, write nothing and leave
# the input untouched.
add_test(NAME must_fail_gltf
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/check_must_fail_gltf.sh $<TARGET_FILE:gltf-tdct>
          ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/must_fail_gltf)
set_tests_properties(must_fail_gltf PROPERTIES TIMEOUT 300)
if(TDCT_FUZZ)
  add_subdirectory(fuzz)
endif()

# The WebAssembly decoder (needs emscripten; skipped without it).
add_subdirectory(wasm)
add_subdirectory(examples)

# The web package (src/web): decoder module, three.js plugin in a real browser, glTF-Transform extension.
add_subdirectory(web)
