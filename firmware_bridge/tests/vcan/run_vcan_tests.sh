#!/usr/bin/env bash
# Runs vcan_checks.sh against real SocketCAN: inside can-vm (a qemu VM with
# Debian's kernel, its can/vcan modules and the host's /usr; needed where the
# host kernel has no CAN, as on CI), or directly when SYNET_CAN_DIRECT=1 and
# this host has vcan0 and vcan1 up (as root).
#   run_vcan_tests.sh BIN_DIR WORK_DIR [SYNET]
# With SYNET (the synet program), the end-to-end pipeline checks run too; their
# fixtures are made here with make_run_fixture.py (needs /usr/bin/python3 with onnx).
# Env: SYNET_CAN_VM (path of can-vm; default ../shared/tools/can-vm/can-vm
# next to the repository), SYNET_CAN_VM_TIMEOUT (seconds, default 300).
# Fails with a message (never hangs) when the VM or its packages are missing.
set -euo pipefail
bin=$(readlink -f "$1")
work=$(readlink -m "$2")
src=$(cd "$(dirname "$0")/../.." && pwd)   # firmware_bridge/
repo=$(cd "$src/.." && pwd)
checks=$src/tests/vcan/vcan_checks.sh
mkdir -p "$work"
synet=""
fixtures=$work/run_fixtures
if [[ -n ${3:-} ]]; then
  synet=$(readlink -f "$3")
  rm -rf "$fixtures"
  py=${SYNET_PYTHON:-/usr/bin/python3}
  "$py" "$src/tests/make_run_fixture.py" "$fixtures/obstacle" --frames 40 --obstacle-from 21 >"$work/fixture.out" &&
    "$py" "$src/tests/make_run_fixture.py" "$fixtures/clear" --frames 20 --obstacle-from 1000 >/dev/null ||
    { echo "run_vcan_tests: make_run_fixture.py failed (python3-onnx missing?)" >&2; exit 1; }
  sed -n 's/^first_obstacle_seq=//p' "$work/fixture.out" >"$fixtures/obstacle/first_obstacle_seq"
fi

if [[ ${SYNET_CAN_DIRECT:-0} == 1 ]]; then
  exec sh "$checks" "$bin" "$src" "$work/checks" "$synet" "$fixtures"
fi

# The workspace's can-vm lives beside the checkout (../shared); a clean clone
# elsewhere on the same machine finds it at /work/shared.
vm=${SYNET_CAN_VM:-}
if [[ -z $vm ]]; then
  for c in "$repo/../shared/tools/can-vm/can-vm" /work/shared/tools/can-vm/can-vm; do
    if [[ -x $c ]]; then vm=$c; break; fi
  done
fi
if [[ -z $vm || ! -x $vm ]]; then
  echo "run_vcan_tests: can-vm not found at '$vm' (set SYNET_CAN_VM, or SYNET_CAN_DIRECT=1 on a host with vcan)" >&2
  exit 1
fi
for t in qemu-system-x86_64 cpio busybox candump; do
  if ! command -v "$t" >/dev/null && [[ ! -x /bin/busybox || $t != busybox ]]; then
    echo "run_vcan_tests: '$t' is missing (scripts/install_deps.sh --test installs qemu-system-x86," \
         "linux-image-amd64, busybox-static, can-utils, cpio, kmod)" >&2
    exit 1
  fi
done
if ! ls /lib/modules/*/kernel/net/can >/dev/null 2>&1; then
  echo "run_vcan_tests: no kernel with CAN modules under /lib/modules (install linux-image-amd64)" >&2
  exit 1
fi

# The VM sees one read-write tree at the same path: the repository if the
# binaries and work dir are inside it, else the work dir's parent plus the
# sources read-only.
share=$repo
ro=()
case $bin/ in "$repo"/*) ;; *) share=$(dirname "$work"); ro=(--ro-share "$repo");; esac
case $work/ in "$share"/*) ;; *) echo "run_vcan_tests: $work is not under $share" >&2; exit 1;; esac
case $bin/ in "$share"/*|"$repo"/*) ;; *) ro+=(--ro-share "$bin");; esac
if [[ -n $synet ]]; then
  case $synet in "$share"/*|"$repo"/*) ;; *) ro+=(--ro-share "$(dirname "$synet")");; esac
fi
echo "run_vcan_tests: booting can-vm ($vm), share $share"
set +e
"$vm" --timeout "${SYNET_CAN_VM_TIMEOUT:-300}" --share "$share" "${ro[@]}" -- sh "$checks" "$bin" "$src" "$work/checks" "$synet" "$fixtures"
rc=$?
set -e
case $rc in
  0) echo "run_vcan_tests: all checks passed" ;;
  124) echo "run_vcan_tests: the VM timed out" >&2 ;;
  125) echo "run_vcan_tests: the VM failed to boot or report (see above)" >&2 ;;
  100) echo "run_vcan_tests: the checks could not start (see above)" >&2 ;;
  *) echo "run_vcan_tests: $rc check(s) failed" >&2 ;;
esac
exit "$rc"
