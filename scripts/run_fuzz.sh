#!/usr/bin/env bash
# Fuzzes the .synet deploy loader, the CAN decoder (firmware_bridge/decoder) and
# the candump-log line parser (the last two for SYNET_CAN_FUZZ_SECONDS each,
# default 30): builds with clang (libFuzzer + ASan + UBSan)
# in build-fuzz/, writes a seed corpus with the deploy writer, and runs the
# fuzzer for a bounded time. Exits non-zero if it finds a crash, a leak, a
# timeout or an out-of-memory input (the reproducer lands in
# build-fuzz/fuzz-artifacts/).
#   scripts/run_fuzz.sh [seconds=60]
set -euo pipefail

seconds=${1:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz

CC=${CC:-clang} CXX=${CXX:-clang++} cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSYNET_FUZZ=ON \
  -DSYNET_BUILD_TOOLS=OFF -DSYNET_BUILD_TESTS=OFF >/dev/null
ninja -C "$build" fuzz_deploy_loader make_fuzz_seeds fuzz_can_decoder fuzz_candump_line

seeds=$build/fuzz-seeds
corpus=$build/fuzz-corpus
artifacts=$build/fuzz-artifacts
mkdir -p "$seeds" "$corpus" "$artifacts"
"$build/tests/fuzz/make_fuzz_seeds" "$seeds"

# New inputs go to $corpus; $seeds is read-only input. Two cores: one worker.
set +e
"$build/tests/fuzz/fuzz_deploy_loader" \
  -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=8192 \
  -dict="$root/tests/fuzz/deploy.dict" -artifact_prefix="$artifacts/" \
  -print_final_stats=1 "$corpus" "$seeds" "$root/tests/fuzz/regressions"
rc=$?
set -e
if [[ $rc -ne 0 ]]; then
  echo "run_fuzz.sh: fuzzer failed (exit $rc); reproducers in $artifacts" >&2
  exit "$rc"
fi
echo "run_fuzz.sh: no crashes in ${seconds}s"

# The CAN decoder. Seed: a GO command, three heartbeats and a 2x2 grid in the
# harness's record format (fuzz_can_decoder.c), so runs start past GO.
can_seconds=${SYNET_CAN_FUZZ_SECONDS:-30}
can_seeds=$build/fuzz-can-seeds
can_corpus=$build/fuzz-can-corpus
mkdir -p "$can_seeds" "$can_corpus"
printf '\x00\x18\x08\x00\x00\x00\x00\x00\x00\xff\x00\x01\x19\x08\x00\x00\x01\x00\x00\x00\x00\x00\x32\x19\x08\x00\x01\x01\x00\x00\x00\x00\x00\x32\x19\x08\x00\x02\x01\x00\x00\x00\x00\x00\x01\x1a\x08\x00\x00\x00\x02\x02\x04\x00\x00\x01\x1b\x08\x00\x00\x00\x00\x12\x34\x00\x00\x01' \
  >"$can_seeds/go_and_grid"
set +e
"$build/firmware_bridge/fuzz/fuzz_can_decoder" \
  -max_total_time="$can_seconds" -rss_limit_mb=1024 -timeout=10 -max_len=4096 \
  -artifact_prefix="$artifacts/can-" -print_final_stats=1 "$can_corpus" "$can_seeds"
rc=$?
set -e
if [[ $rc -ne 0 ]]; then
  echo "run_fuzz.sh: CAN decoder fuzzer failed (exit $rc); reproducers in $artifacts" >&2
  exit "$rc"
fi
echo "run_fuzz.sh: CAN decoder: no crashes in ${can_seconds}s"

# The candump-log line parser (synet replay, controller sim --log). Seeds:
# one line of each kind the format has.
log_seeds=$build/fuzz-candump-seeds
log_corpus=$build/fuzz-candump-corpus
mkdir -p "$log_seeds" "$log_corpus"
printf '(1700000000.123456) vcan0 123#DEADBEEF' >"$log_seeds/classic"
printf '(1700000000.123456) can0 1F334455#0011' >"$log_seeds/extended"
printf '(1700000000.123456) vcan0 123##1DEADBEEF' >"$log_seeds/fd"
printf '(1700000000.123456) vcan0 123#R' >"$log_seeds/remote"
printf '(1700000000.123456) vcan0 20000080#0000000000000000' >"$log_seeds/error"
set +e
"$build/firmware_bridge/fuzz/fuzz_candump_line" \
  -max_total_time="$can_seconds" -rss_limit_mb=1024 -timeout=10 -max_len=512 \
  -artifact_prefix="$artifacts/candump-" -print_final_stats=1 "$log_corpus" "$log_seeds"
rc=$?
set -e
if [[ $rc -ne 0 ]]; then
  echo "run_fuzz.sh: candump line fuzzer failed (exit $rc); reproducers in $artifacts" >&2
  exit "$rc"
fi
echo "run_fuzz.sh: candump line parser: no crashes in ${can_seconds}s"
