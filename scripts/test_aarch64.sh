#!/usr/bin/env bash
# Cross-build SyNeT-RT for aarch64 and run the unit tests under qemu-user,
# twice: on qemu's default CPU ("max": NEON + dotprod) and on a Cortex-A53
# (NEON without dotprod), so both NEON kernel paths and the HWCAP detection
# are exercised. Needs Debian/Ubuntu; installs what is missing.
#
#   scripts/test_aarch64.sh            # build in build-aarch64, run tests
#   BUILD_DIR=/tmp/b JOBS=4 scripts/test_aarch64.sh
#   CTEST_LABELS='unit|kernel' scripts/test_aarch64.sh
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${BUILD_DIR:-$ROOT/build-aarch64}
JOBS=${JOBS:-$(nproc)}
LABELS=${CTEST_LABELS:-unit}
TOOLCHAIN=$ROOT/cmake/toolchains/aarch64-linux-gnu.cmake
SYSROOT=/usr/aarch64-linux-gnu
GTEST_SRC=/usr/src/googletest
start=$SECONDS

step() { printf '\n== %s (%ds)\n' "$*" $((SECONDS - start)); }

# ---- 1. tools: cross compiler, qemu-user, GoogleTest sources ----
missing=()
command -v aarch64-linux-gnu-g++ >/dev/null || missing+=(g++-aarch64-linux-gnu)
command -v qemu-aarch64 >/dev/null || missing+=(qemu-user)
[[ -f $GTEST_SRC/CMakeLists.txt ]] || missing+=(googletest)
command -v ninja >/dev/null || missing+=(ninja-build)
if ((${#missing[@]})); then
  step "installing ${missing[*]}"
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then sudo=sudo; fi
  export DEBIAN_FRONTEND=noninteractive
  # A fresh container has no package lists; update only when install fails.
  $sudo apt-get install -y --no-install-recommends "${missing[@]}" ||
    { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends "${missing[@]}"; }
fi

# ---- 2. GoogleTest for arm64: Debian ships only x86 binaries, but the
# sources; build them once with the same toolchain (cached in $BUILD) ----
GTEST_PREFIX=$BUILD/_googletest-install
if [[ ! -f $GTEST_PREFIX/lib/cmake/GTest/GTestConfig.cmake ]]; then
  step "building GoogleTest for aarch64"
  cmake -S "$GTEST_SRC" -B "$BUILD/_googletest" -G Ninja \
    -DCMAKE_TOOLCHAIN_FILE="$TOOLCHAIN" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$GTEST_PREFIX" -DBUILD_GMOCK=OFF -DINSTALL_GTEST=ON >/dev/null
  cmake --build "$BUILD/_googletest" -j "$JOBS" >/dev/null
  cmake --install "$BUILD/_googletest" >/dev/null
fi

# ---- 3. configure + build (no offline tools: they need arm64 protobuf/onnx) ----
step "configuring $BUILD"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$TOOLCHAIN" \
  -DSYNET_BUILD_TOOLS=OFF -DSYNET_WERROR=ON \
  $(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache) \
  -DGTest_DIR="$GTEST_PREFIX/lib/cmake/GTest" >/dev/null
step "building"
cmake --build "$BUILD" -j "$JOBS"

# ---- 4. tests under qemu, once per CPU model ----
# SYNET_TEST_EXPECT_ISA makes CpuFeatures.MatchesExpectationFromEnvironment
# check that HWCAP detection sees what qemu offers.
run_tests() {  # $1: QEMU_CPU ("" = qemu's default), $2: expected ISA summary
  local cpu=$1 expect=$2
  local -a envs=(-u QEMU_CPU)  # an empty QEMU_CPU is an error to qemu
  if [[ -n $cpu ]]; then envs=(QEMU_CPU="$cpu"); fi
  step "ctest -L '$LABELS' on qemu cpu '${cpu:-default}' (expect '$expect')"
  env "${envs[@]}" qemu-aarch64 -L "$SYSROOT" "$BUILD/tests/synet_unit_tests" \
    --gtest_filter=CpuFeatures.SummaryNamesIsaAndCaches | grep '\[ cpu ' || true
  env "${envs[@]}" SYNET_TEST_EXPECT_ISA="$expect" \
    ctest --test-dir "$BUILD" -L "$LABELS" -j "$JOBS" --output-on-failure --no-tests=error
}
run_tests "" "neon (dotprod)"
run_tests cortex-a53 "neon"

step "aarch64 tests passed"
