# The WebAssembly build of the decoder (src/decoder/wasm) under node, only where emscripten is installed
# (.ci/install-deps installs it). The module is built by the test itself, so builds without emscripten, and the
# native build, do not depend on it.
find_program(TDCT_EMCC emcc)
find_program(TDCT_NODE node)
if(TDCT_EMCC AND TDCT_NODE)
  set(wasm_dir ${CMAKE_CURRENT_BINARY_DIR}/tdct_decoder_wasm)
  add_test(NAME wasm_build COMMAND bash ${CMAKE_SOURCE_DIR}/src/decoder/wasm/build.sh ${wasm_dir})
  add_test(NAME wasm_decoder COMMAND ${TDCT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_wasm.mjs ${wasm_dir} ${CMAKE_SOURCE_DIR})
  set_tests_properties(wasm_build PROPERTIES FIXTURES_SETUP tdct_wasm TIMEOUT 300)
  set_tests_properties(wasm_decoder PROPERTIES FIXTURES_REQUIRED tdct_wasm)
else()
  message(STATUS "emcc or node not found: the WebAssembly decoder test is skipped")
endif()
