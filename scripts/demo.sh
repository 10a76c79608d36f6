#!/usr/bin/env bash
# Quick start, part 1: build SyNeT-RT and run the bundled traversability model:
# convert the ONNX file to a deploy file, inspect it, infer one image tensor
# (written to out/score.npy) and time it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --target synet
m=models/bundled
./build/synet convert $m/lort_tiny.onnx -o build/lort_tiny.synet
./build/synet inspect build/lort_tiny.synet --summary
./build/synet infer build/lort_tiny.synet --input image=$m/lort_tiny_input.npy --output out --threads 2
./build/synet bench build/lort_tiny.synet --runs 20 --threads 2
