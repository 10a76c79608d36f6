# libFuzzer target for the C99 decoder. Configure with CC=clang CXX=clang++
# -DSYNET_FUZZ=ON (scripts/run_fuzz.sh does it all). The decoder sources are
# compiled into the target with coverage, ASan and UBSan.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SYNET_FUZZ needs clang (libFuzzer); configure with CC=clang CXX=clang++")
endif()
set(SYNET_CAN_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
add_executable(fuzz_can_decoder fuzz_can_decoder.c
  ../decoder/sbp_crc8.c ../decoder/sbd_counter.c ../decoder/sbd_grid.c ../decoder/sbd_decoder.c)
target_include_directories(fuzz_can_decoder PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../decoder)
set_target_properties(fuzz_can_decoder PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON LINKER_LANGUAGE C)
target_compile_options(fuzz_can_decoder PRIVATE -fsanitize=fuzzer ${SYNET_CAN_FUZZ_SANITIZERS} -Wall -Wextra)
target_link_options(fuzz_can_decoder PRIVATE -fsanitize=fuzzer,address,undefined)

# The candump-log line parser (C++; Status from the runtime).
add_executable(fuzz_candump_line fuzz_candump_line.cpp ../src/candump_log.cpp)
target_include_directories(fuzz_candump_line PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_compile_options(fuzz_candump_line PRIVATE -fsanitize=fuzzer ${SYNET_CAN_FUZZ_SANITIZERS})
target_link_options(fuzz_candump_line PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_candump_line PRIVATE synet_runtime)
