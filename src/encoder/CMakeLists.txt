# The encoder: segmentation, prediction, transform, quantisation, rate control. Uses Eigen; links the
# decoder for the shared syntax and to verify what it writes.
add_library(tdct_encoder STATIC tdct_encoder.cpp track_encoder.cpp segmentation.cpp affine_fit.cpp
                         quantisation_error.cpp rans_encoder.cpp coded_basis.cpp)
target_include_directories(tdct_encoder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tdct_encoder PUBLIC tdct_decoder tdct_common tdct_metrics PRIVATE Eigen3::Eigen)
target_compile_options(tdct_encoder PRIVATE ${TDCT_WARNINGS} ${TDCT_FP_FLAGS})
