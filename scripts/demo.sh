#!/usr/bin/env bash
# Quick start, part 1: build SyNeT-RT and run the main job on the bundled
# default: the trained demo model (models/train/) over the bundled camera
# sequence (models/bundled/sample) -> score map -> grid -> corridor STOP ->
# CAN frames (written as a candump log, out/can.log, for machines without a
# CAN bus), with heat overlays in out/overlay/. Then the CAN log is read back
# as the motor controller's decoder sees it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --target synet
m=models/bundled
mkdir -p out
./build/synet convert $m/synet_demo.onnx -o build/synet_demo.synet
./build/synet run -m build/synet_demo.synet -s $m/sample/images -c $m/synet_demo.yaml --fps 10 --threads 2 \
  --can log:out/can.log --frame-log out/frames.log --save-overlay out/overlay
echo
echo "per frame (out/frames.log):"
sed 's/ capture_realtime=[^ ]* publish_realtime=[^ ]*//' out/frames.log
echo
echo "the CAN traffic as the controller decodes it (out/can.log):"
./build/synet replay out/can.log | grep -v ' GRID '
