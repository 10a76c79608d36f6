add_executable(synet_eval_tests metrics_test.cpp)
target_link_libraries(synet_eval_tests PRIVATE synet_eval GTest::gtest_main)
synet_set_warnings(synet_eval_tests)
gtest_discover_tests(synet_eval_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The metrics against scikit-learn (Debian's python3-sklearn), an independent implementation.
add_executable(metrics_from_text metrics_from_text.cpp)
target_link_libraries(metrics_from_text PRIVATE synet_eval)
synet_set_warnings(metrics_from_text)
set(SYNET_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, torchvision and onnx (for exports)")
add_test(NAME eval_metrics_vs_sklearn
  COMMAND ${SYNET_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sklearn_oracle.py $<TARGET_FILE:metrics_from_text>)
set_tests_properties(eval_metrics_vs_sklearn PROPERTIES LABELS cli)
