# Plain data types shared by the encoder, the glTF layer and the tools (header-only).
add_library(tdct_common INTERFACE)
target_include_directories(tdct_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
# parallel.h runs std::threads.
find_package(Threads REQUIRED)
target_link_libraries(tdct_common INTERFACE Threads::Threads)

# The error measures of METRICS.md (metrics.h), shared by the encoder, convert, LOD and compare; no FP contraction.
add_library(tdct_metrics STATIC metrics.cpp)
target_link_libraries(tdct_metrics PUBLIC tdct_common)
target_compile_options(tdct_metrics PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS})
