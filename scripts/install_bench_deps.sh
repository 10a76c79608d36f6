#!/usr/bin/env bash
# Installs what `synet bench --compare` needs, only what is missing:
#   - onnxruntime-node 1.30.0 into bench/ort/node_modules (ignored by git). Its
#     install script downloads GPU binaries from a host this machine cannot
#     reach; the CPU library ships inside the package, so scripts are skipped.
#   - libopencv-dev (OpenCV DNN, in-process comparison). Optional: without it
#     `synet` builds without OpenCV and --compare reports it as unavailable.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

if [[ ! -f "$root/bench/ort/node_modules/onnxruntime-node/package.json" ]]; then
  command -v npm >/dev/null || { echo "install_bench_deps: npm not found (apt-get install nodejs npm)" >&2; exit 1; }
  echo "installing onnxruntime-node@1.30.0 into bench/ort/node_modules"
  (cd "$root/bench/ort" && npm install --no-audit --no-fund --ignore-scripts --no-save onnxruntime-node@1.30.0)
fi

if ! dpkg-query -W -f='${Status}' libopencv-dev 2>/dev/null | grep -q "install ok installed"; then
  echo "installing libopencv-dev"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends libopencv-dev >/dev/null
fi
echo "bench deps ready"
