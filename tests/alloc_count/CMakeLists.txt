# A separate binary: it replaces the global allocation functions to count
# every heap allocation made while Session::run() executes.
add_executable(synet_alloc_count_test alloc_count_test.cpp)
target_link_libraries(synet_alloc_count_test PRIVATE synet_runtime synet_internal)
synet_set_warnings(synet_alloc_count_test)
# Replacing the global allocators on purpose confuses these GCC checks.
target_compile_options(synet_alloc_count_test PRIVATE -Wno-mismatched-new-delete -Wno-restrict)
add_test(NAME alloc_count_hand_graph COMMAND synet_alloc_count_test)
set_tests_properties(alloc_count_hand_graph PROPERTIES LABELS unit)
if(SYNET_BUILD_TOOLS)
  add_test(NAME alloc_count_bundled_model COMMAND synet_alloc_count_test ${CMAKE_BINARY_DIR}/lort_tiny.synet)
  set_tests_properties(alloc_count_bundled_model PROPERTIES LABELS unit FIXTURES_REQUIRED bundled_synet)
endif()
