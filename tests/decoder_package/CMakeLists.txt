# A C-only consumer of the installed runtime decoder package: configure with
#   cmake -S tests/decoder_package -B B -DCMAKE_PREFIX_PATH=<install prefix>
# It builds one program against the static library and, when the package has it, one against the shared one.
cmake_minimum_required(VERSION 3.20)
project(tdct_decoder_consumer LANGUAGES C)

find_package(gltf_tdct_decoder 0.1 CONFIG REQUIRED)

add_executable(consumer_static consumer.c)
target_link_libraries(consumer_static PRIVATE gltf_tdct::decoder)
if(TARGET gltf_tdct::decoder_shared)
  add_executable(consumer_shared consumer.c)
  target_link_libraries(consumer_shared PRIVATE gltf_tdct::decoder_shared)
endif()
