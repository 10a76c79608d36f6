# Offline INT8 calibration, never linked into the on-board runtime:
#  - synet_calibration: activation statistics, the range methods and the
#    quantization-error metrics (dependency-free);
#  - synet_quantizer: the FP32 -> INT8 graph rewrite (uses the importer's
#    graph passes, so it is built with the tools).
add_library(synet_calibration STATIC range_estimator.cpp quant_metrics.cpp trt_cache.cpp)
target_include_directories(synet_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(synet_calibration PUBLIC synet_runtime)
synet_set_warnings(synet_calibration)

if(TARGET synet_onnx_import)
  add_library(synet_quantizer STATIC graph_quantizer.cpp linear_match.cpp quantize_concat.cpp)
  target_link_libraries(synet_quantizer PUBLIC synet_calibration synet_onnx_import synet_internal)
  synet_set_warnings(synet_quantizer)
  # QDQ ONNX export (`calibrate --qdq-onnx`): rewrites the ONNX ModelProto, so
  # it needs onnx + protobuf, which come with the importer.
  add_library(synet_qdq_export STATIC qdq_plan.cpp qdq_export.cpp)
  # qdq_plan matches linear layers with the quantizer's own code (linear_match.h).
  target_link_libraries(synet_qdq_export PUBLIC synet_quantizer synet_calibration synet_onnx_import synet_internal)
  synet_set_warnings(synet_qdq_export)
endif()
