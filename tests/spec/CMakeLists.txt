# The normative spec (extension_spec/) and the decoder must describe the same bitstream.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME spec_matches_code COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_spec.py ${CMAKE_SOURCE_DIR})
# The conformance vectors of extension_spec/conformance/ decode to their manifest's hashes with our decoder
# (gltf-tdct decompress) and with the spec's reference decoder, and cover every required coding path.
add_test(NAME conformance_vectors
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_conformance.py ${CMAKE_SOURCE_DIR}
                 $<TARGET_FILE:gltf-tdct>)
