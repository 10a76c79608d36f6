#!/usr/bin/env bash
# Quick start, part 2: install what is missing and run the whole test suite.
#   1. Release build (warnings as errors), acceptance models exported by PyTorch
#      and ONNX node tests generated (both cached in the build tree).
#   2. The unit and CLI suites again under ASan + UBSan.
#   3. A bounded libFuzzer run of the deploy-file loader (clang), and the aarch64
#      cross build's unit tests under qemu-aarch64.
#   4. The full ctest run of the Release build — its summary is the last output.
# SYNET_QUICK=1 skips 2 and 3.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
scripts/install_deps.sh --test
jobs=$(nproc)
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# CI builds a fresh clone at a new path each time: paths relative to the
# checkout let ccache reuse objects across clones (and the aarch64 and fuzz
# builds, which inherit the environment).
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=true

step() { echo; echo "=== $* ($(date +%T))"; }

step "Release build"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYNET_WERROR=ON "${launcher[@]}" >/dev/null
cmake --build build -j "$jobs"

step "acceptance models and reference outputs (PyTorch; cached in build/acceptance)"
cmake --build build --target acceptance_models
step "ONNX backend node tests (generated once; cached)"
cmake --build build --target onnx_node_data

if [[ "${SYNET_QUICK:-0}" != 1 ]]; then
  step "ASan + UBSan build: unit, API and CLI tests"
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSYNET_SANITIZE=ON -DSYNET_WERROR=ON \
    "${launcher[@]}" >/dev/null
  cmake --build build-asan -j "$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan -L 'unit|cli|import' -j "$jobs" --output-on-failure --timeout 600

  step "libFuzzer: deploy-file loader, bounded run"
  scripts/run_fuzz.sh "${SYNET_FUZZ_SECONDS:-60}"

  step "aarch64 cross build: unit and kernel tests under qemu (NEON with and without dotprod)"
  scripts/test_aarch64.sh
fi

step "full test suite (Release)"
export SYNET_REQUIRE_ACCEPTANCE=1
cd "$root"
ctest --test-dir build -j "$jobs" --output-on-failure --timeout 1800
