add_executable(synet_calibration_tests range_estimator_test.cpp)
target_link_libraries(synet_calibration_tests PRIVATE synet_calibration GTest::gtest_main)
synet_set_warnings(synet_calibration_tests)
gtest_discover_tests(synet_calibration_tests TEST_PREFIX "calib." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

if(TARGET synet_quantizer)
  add_executable(synet_quantizer_tests graph_quantizer_linear_test.cpp graph_quantizer_maxpool_test.cpp
                                       graph_quantizer_attention_test.cpp graph_quantizer_resize_conv_test.cpp
                                       quantize_concat_test.cpp)
  target_link_libraries(synet_quantizer_tests PRIVATE synet_quantizer GTest::gtest_main)
  synet_set_warnings(synet_quantizer_tests)
  gtest_discover_tests(synet_quantizer_tests TEST_PREFIX "calib." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()

if(TARGET synet_qdq_export)
  add_executable(synet_qdq_export_tests qdq_export_test.cpp)
  target_link_libraries(synet_qdq_export_tests PRIVATE synet_qdq_export GTest::gtest_main)
  synet_set_warnings(synet_qdq_export_tests)
  gtest_discover_tests(synet_qdq_export_tests TEST_PREFIX "calib." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()
