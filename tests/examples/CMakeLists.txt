# example_loader: an engine-style loader of gltf-tdct files (decode_extensions, or the runtime C API with --raw).
add_executable(example_loader example_loader.cpp)
target_link_libraries(example_loader PRIVATE tdct_convert tdct_gltf tdct_decoder)
target_compile_options(example_loader PRIVATE ${TDCT_WARNINGS})

set(example_sphere ${CMAKE_SOURCE_DIR}/gltf_samples/AnimatedMorphSphere)
set(example_nodraco ${CMAKE_CURRENT_BINARY_DIR}/AnimatedMorphSphere.nodraco.glb)

# The committed Draco + TDCT sample through decode_extensions(), at the default time and at an explicit one.
add_test(NAME example_loader_draco COMMAND example_loader ${example_sphere}/AnimatedMorphSphere.tdct.glb)
set_tests_properties(example_loader_draco PROPERTIES PASS_REGULAR_EXPRESSION "1896 vertices, 2 morph targets")
add_test(NAME example_loader_draco_time COMMAND example_loader ${example_sphere}/AnimatedMorphSphere.tdct.glb --time 0.5)
set_tests_properties(example_loader_draco_time PROPERTIES PASS_REGULAR_EXPRESSION "t = 0.5 s")
# --raw refuses a Draco base and says how to make a file it accepts.
add_test(NAME example_loader_raw_rejects_draco
         COMMAND example_loader ${example_sphere}/AnimatedMorphSphere.tdct.glb --raw)
set_tests_properties(example_loader_raw_rejects_draco PROPERTIES PASS_REGULAR_EXPRESSION "--no-draco")

# A --no-draco file made by the converter, then the raw C API path, and both paths compared.
add_test(NAME example_loader_make_nodraco
         COMMAND gltf-tdct compress ${example_sphere}/AnimatedMorphSphere.gltf ${example_nodraco} --no-draco --quiet)
set_tests_properties(example_loader_make_nodraco PROPERTIES FIXTURES_SETUP example_nodraco TIMEOUT 120)
add_test(NAME example_loader_raw COMMAND example_loader ${example_nodraco} --raw)
add_test(NAME example_loader_check_raw COMMAND example_loader ${example_nodraco} --check-raw)
add_test(NAME example_loader_check_raw_time COMMAND example_loader ${example_nodraco} --check-raw --time 0.25)
set_tests_properties(example_loader_raw example_loader_check_raw example_loader_check_raw_time
                     PROPERTIES FIXTURES_REQUIRED example_nodraco)
set_tests_properties(example_loader_raw PROPERTIES PASS_REGULAR_EXPRESSION "1876 vertices, 2 morph targets")
