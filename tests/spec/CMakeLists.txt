# The normative spec (extension_spec/) and the decoder must describe the same bitstream.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME spec_matches_code COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_spec.py ${CMAKE_SOURCE_DIR})
