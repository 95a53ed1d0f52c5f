cmake_minimum_required(VERSION 3.20)
project(gltf_tdct VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TDCT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TDCT_BUILD_TESTS "Build the tests" ON)
option(TDCT_BUILD_TOOLS "Build the glTF layer and the gltf-tdct converter (needs Draco, Eigen, nlohmann-json)" ON)

# Bit-exact decoding across compilers needs plain IEEE arithmetic: no fused multiply-add
# contraction and no reassociation (see extension_spec, "Arithmetic").
set(TDCT_FP_FLAGS -ffp-contract=off -fno-fast-math)
set(TDCT_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion)

option(TDCT_TSAN "Build with ThreadSanitizer (.ci/run builds only test_decode_threads and test_encode_threads this way)" OFF)
if(TDCT_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

if(TDCT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The runtime decoder: C/C++ standard library only. It can be copied out of src/decoder alone.
add_subdirectory(src/decoder)
if(TDCT_BUILD_TOOLS)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  add_subdirectory(src/common)
  add_subdirectory(src/encoder)
  add_subdirectory(src/testgen)
  add_subdirectory(src/gltf)
  add_subdirectory(src/scene)
  add_subdirectory(src/convert)
  add_subdirectory(src/compare)
  add_subdirectory(converter)
endif()

if(TDCT_BUILD_TESTS AND TDCT_BUILD_TOOLS)
  enable_testing()
  add_subdirectory(tests)
endif()
