# Optimized kernels vs their scalar references, for every kernel set this
# CPU supports (tests for a set the CPU lacks skip with a reason).
file(GLOB SYNET_KERNEL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(synet_kernel_tests ${SYNET_KERNEL_TEST_SOURCES})
target_link_libraries(synet_kernel_tests PRIVATE synet_runtime synet_internal GTest::gtest_main)
synet_set_warnings(synet_kernel_tests)
gtest_discover_tests(synet_kernel_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
