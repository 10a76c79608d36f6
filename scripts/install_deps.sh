#!/usr/bin/env bash
# Installs the Debian packages SyNeT-RT needs, only those missing.
#   scripts/install_deps.sh          build + run (compiler, cmake, onnx/protobuf, gtest)
#   scripts/install_deps.sh --test   also what the full test suite needs (PyTorch for
#                                    reference outputs, ONNX node-test generator, clang fuzzing,
#                                    CAN: can-utils, python3-can, qemu + Debian kernel for can-vm,
#                                    onnxruntime-node in bench/ort for the QDQ export test)
set -euo pipefail
pkgs=(build-essential cmake ninja-build ccache pkg-config libeigen3-dev libopencv-dev libgtest-dev libgmock-dev libbenchmark-dev
      libonnx-dev libprotobuf-dev protobuf-compiler)
if [[ "${1:-}" == "--test" ]]; then
  pkgs+=(python3-numpy python3-torch python3-torchvision python3-onnx python3-sklearn clang libclang-rt-14-dev libopencv-dev)
  # CAN tests: candump/cansend, python-can, and can-vm's VM (kernel with vcan, qemu, initramfs tools)
  pkgs+=(can-utils python3-can iproute2 qemu-system-x86 linux-image-amd64 busybox-static cpio kmod xz-utils binutils)
  # The QDQ export test runs ONNX Runtime through node (bench/ort). A node
  # that already brings its own npm (e.g. NodeSource's) must not get
  # Debian's npm package next to it: only ask for both when npm is absent.
  command -v npm >/dev/null || pkgs+=(nodejs npm)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
# onnxruntime-node (npm, idempotent) for the QDQ export test; the same step
# `synet bench --compare` needs.
if [[ "${1:-}" == "--test" ]]; then
  "$(dirname "${BASH_SOURCE[0]}")/install_bench_deps.sh"
fi
