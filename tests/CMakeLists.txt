find_package(GTest REQUIRED)
include(GoogleTest)

# Fast unit tests: ops vs hand-computed values, deploy format, planner,
# executor, API. Each *_test.cpp under tests/{ops,runtime,deploy} joins one binary.
file(GLOB SYNET_UNIT_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/ops/*_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/deploy/*_test.cpp)
add_executable(synet_unit_tests ${SYNET_UNIT_TEST_SOURCES})
target_link_libraries(synet_unit_tests PRIVATE synet_runtime synet_internal synet_deploy_writer synet_npy GTest::gtest_main)
synet_set_warnings(synet_unit_tests)
gtest_discover_tests(synet_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/alloc_count/CMakeLists.txt)
  add_subdirectory(alloc_count)
endif()
if(SYNET_BUILD_TOOLS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/import/CMakeLists.txt)
  add_subdirectory(import)
endif()
if(SYNET_BUILD_TOOLS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/models/CMakeLists.txt)
  add_subdirectory(models)
endif()
if(SYNET_BUILD_TOOLS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/onnx_node/CMakeLists.txt)
  add_subdirectory(onnx_node)
endif()
if(SYNET_BUILD_TOOLS)
  add_subdirectory(cli)
  add_subdirectory(c_api)
  add_subdirectory(vision)
endif()
add_subdirectory(kernels)
add_subdirectory(grid)
add_subdirectory(eval)
add_subdirectory(calibration)
