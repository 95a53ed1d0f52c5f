add_subdirectory(gltf)
add_subdirectory(testgen)
add_subdirectory(codec)
add_subdirectory(bench)
