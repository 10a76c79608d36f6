# Cross-compile for 64-bit Arm Linux with Debian's g++-aarch64-linux-gnu and
# run the results under qemu-user, so ctest (and gtest_discover_tests at build
# time) work on an x86 host:
#   cmake -S . -B build-aarch64 -G Ninja \
#     -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
# scripts/test_aarch64.sh does this end to end, GoogleTest included.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Debian's multiarch cross sysroot: the arm64 libc/libstdc++ live here, and
# qemu needs it (-L) to find the arm64 dynamic loader.
set(SYNET_AARCH64_SYSROOT /usr/aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR "qemu-aarch64;-L;${SYNET_AARCH64_SYSROOT}")

# Host programs (protoc, python) may run; headers, libraries and packages
# must come from the target side, never from the x86 /usr.
list(APPEND CMAKE_FIND_ROOT_PATH ${SYNET_AARCH64_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
