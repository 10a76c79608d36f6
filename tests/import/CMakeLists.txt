# ONNX importer tests: models are built in C++ with the onnx protobuf API, so
# no Python is needed at build or test time.
file(GLOB SYNET_IMPORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(synet_import_tests ${SYNET_IMPORT_TEST_SOURCES})
target_link_libraries(synet_import_tests PRIVATE synet_onnx_import GTest::gtest_main)
synet_set_warnings(synet_import_tests)
gtest_discover_tests(synet_import_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS import)
