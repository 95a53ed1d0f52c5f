# The runtime decoder: C API (tdct_decoder.h), C/C++ standard library only, no exceptions or RTTI needed.
add_library(tdct_decoder STATIC tdct_decoder.cpp tdct_header.cpp dct_basis.cpp)
target_include_directories(tdct_decoder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(tdct_decoder PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS} -fno-exceptions -fno-rtti)
set_target_properties(tdct_decoder PROPERTIES POSITION_INDEPENDENT_CODE ON)
