# The web package (src/web, npm `gltf-tdct`): its committed decoder.js is what emscripten builds from src/decoder
# (needs emcc), its node tests (decoder module, glTF-Transform extension, npm pack consumer), and the real-browser
# tests (Debian chromium through playwright-core, tests/web/browser). The npm packages come from
# tests/web/install.sh (.ci/install-deps); without them the tests that need them fail with a message saying so.
find_program(TDCT_WEB_NODE node)
find_program(TDCT_WEB_EMCC emcc)
if(NOT TDCT_WEB_NODE)
  message(STATUS "node not found: the web package tests are skipped")
  return()
endif()
set(web_src ${CMAKE_SOURCE_DIR}/src/web)
if(TDCT_WEB_EMCC)
  add_test(NAME web_decoder_reproducible
           COMMAND bash ${web_src}/build-decoder.sh --check ${CMAKE_CURRENT_BINARY_DIR}/decoder_build)
  set_tests_properties(web_decoder_reproducible PROPERTIES TIMEOUT 300)
endif()
add_test(NAME web_decoder_node COMMAND ${TDCT_WEB_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/node/decoder.test.mjs)
set_tests_properties(web_decoder_node PROPERTIES TIMEOUT 120)
# The browser tests need the converter (they compress and decompress the samples themselves).
add_test(NAME web_browser
         COMMAND ${TDCT_WEB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.mjs $<TARGET_FILE:gltf-tdct>
                 ${CMAKE_CURRENT_BINARY_DIR}/browser_work)
set_tests_properties(web_browser PROPERTIES TIMEOUT 600)
add_test(NAME web_gltf_transform COMMAND ${TDCT_WEB_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/node/gltf-transform.test.mjs)
set_tests_properties(web_gltf_transform PROPERTIES TIMEOUT 300 ENVIRONMENT "TDCT_CONVERTER=$<TARGET_FILE:gltf-tdct>")
# The conformance vectors (extension_spec/conformance/) read by the glTF-Transform extension with draco3dgltf: every
# decoded accessor has its manifest hash (a second Draco decoder for the bases, the WebAssembly decoder for the rest).
add_test(NAME web_conformance_vectors COMMAND ${TDCT_WEB_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/node/conformance.test.mjs)
set_tests_properties(web_conformance_vectors PROPERTIES TIMEOUT 120)
add_test(NAME web_npm_consumer COMMAND ${TDCT_WEB_NODE} --test --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/node/consumer.test.mjs)
set_tests_properties(web_npm_consumer PROPERTIES TIMEOUT 300)
add_test(NAME web_extension_checks COMMAND ${TDCT_WEB_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/node/extension-checks.test.mjs)
set_tests_properties(web_extension_checks PROPERTIES TIMEOUT 120 ENVIRONMENT "TDCT_CONVERTER=$<TARGET_FILE:gltf-tdct>")
# The package's .d.ts files type-check against what a TypeScript user writes (typescript, @types/three pinned).
add_test(NAME web_types COMMAND ${TDCT_WEB_NODE} ${web_src}/node_modules/typescript/bin/tsc -p ${CMAKE_CURRENT_SOURCE_DIR}/types)
set_tests_properties(web_types PROPERTIES TIMEOUT 180)
# Smoke run of the wasm decode bench (tests/bench/web/wasm_decode_bench.mjs, results/wasm_decode.md) on a sample, 1
# run: our wasm decoder and meshoptimizer's npm decoder (on gltfpack's file) must both decode the morph targets and
# match the input's (rmse < 0.2 %, max err < 1 % of the bbox diagonal). Skipped (exit 77, with a message) when
# tests/bench/competitors/install.sh has not run, unless CI is set.
add_test(NAME web_wasm_decode_bench_quick
         COMMAND ${TDCT_WEB_NODE} ${CMAKE_SOURCE_DIR}/tests/bench/web/wasm_decode_bench.mjs $<TARGET_FILE:gltf-tdct>
                 --runs 1 --warmups 0 --max-rmse 0.2 --max-error 1
                 ${CMAKE_SOURCE_DIR}/gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf)
set_tests_properties(web_wasm_decode_bench_quick PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
