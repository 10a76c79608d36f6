# Offline INT8 calibration: activation statistics, the range methods, and
# quantization-error metrics. Dependency-free (the calibrate command adds
# OpenCV for images); never linked into the on-board runtime.
add_library(synet_calibration STATIC range_estimator.cpp quant_metrics.cpp)
target_include_directories(synet_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(synet_calibration PUBLIC synet_runtime)
synet_set_warnings(synet_calibration)
