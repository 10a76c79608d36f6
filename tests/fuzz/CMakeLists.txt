# libFuzzer targets. Configure with CC=clang CXX=clang++ -DSYNET_FUZZ=ON
# (scripts/run_fuzz.sh does it all). The libraries under test get coverage
# instrumentation and ASan+UBSan so the fuzzer sees inside them and every
# out-of-bounds read or overflow becomes a crash it reports.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SYNET_FUZZ needs clang (libFuzzer); configure with CC=clang CXX=clang++")
endif()

set(SYNET_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
foreach(lib synet_runtime synet_deploy_writer)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${SYNET_FUZZ_SANITIZERS})
endforeach()

add_executable(fuzz_deploy_loader fuzz_deploy_loader.cpp)
target_compile_options(fuzz_deploy_loader PRIVATE -fsanitize=fuzzer ${SYNET_FUZZ_SANITIZERS})
target_link_options(fuzz_deploy_loader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_deploy_loader PRIVATE synet_runtime synet_internal)
synet_set_warnings(fuzz_deploy_loader)

# Writes the seed corpus (valid files) at fuzz time instead of committing binaries.
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_compile_options(make_fuzz_seeds PRIVATE ${SYNET_FUZZ_SANITIZERS})
target_link_options(make_fuzz_seeds PRIVATE -fsanitize=address,undefined)
target_link_libraries(make_fuzz_seeds PRIVATE synet_deploy_writer synet_internal)
synet_set_warnings(make_fuzz_seeds)
