#!/bin/sh
# The SocketCAN integration checks, all in one boot (run_vcan_tests.sh starts
# this inside can-vm, or directly on a host whose kernel has vcan0/vcan1).
# Every wait has a timeout; every check prints PASS/FAIL and the run goes on,
# so one boot reports all failures. Exit status: number of failed checks.
#   vcan_checks.sh BIN_DIR SRC_DIR WORK_DIR
#     BIN_DIR: holds synet-bridge-demo and synet-controller-sim
#     SRC_DIR: firmware_bridge/ (the DBC, tests/check_dbc_log.py)
#     WORK_DIR: logs and outputs (emptied first)
#   optional, for the end-to-end checks with the real pipeline:
#     SYNET: the synet program; FIXTURES: holds obstacle/ and clear/ made by
#     make_run_fixture.py (a model with a known answer, frames, robot.yaml)
set -u
BIN=$1 SRC=$2 W=$3 SYNET=${4:-} FIXTURES=${5:-}
DEMO=$BIN/synet-bridge-demo
SIM=$BIN/synet-controller-sim
DBC=$SRC/synet_bridge.dbc
CHECK="python3 $SRC/tests/check_dbc_log.py"
rm -rf "$W" && mkdir -p "$W" || exit 100
L=$(mktemp -d) || exit 100  # candump writes here (tmpfs in the VM; the shared tree is slow)
failures=0
pids=""
# Under TCG a process can be descheduled for a few hundred ms. Checks that
# are not about timeouts use generous ones, so such a stall cannot end them
# early with a (correct, but unplanned) timeout STOP.
SLACK="--heartbeat-timeout-ms 1000 --command-timeout-ms 2000"
DSLACK="--stall-budget-ms 1000"

say() { echo "vcan: $*"; }
pass() { say "PASS $1"; }
fail() { say "FAIL $1: $2"; failures=$((failures + 1)); }
bg() { "$@" & pids="$pids $!"; LAST=$!; }
cleanup() { for p in $pids; do kill -9 "$p" 2>/dev/null; done; pids=""; wait 2>/dev/null; }
finish() { cleanup; cp "$L"/*.log "$W"/ 2>/dev/null; rm -rf "$L"; }
trap finish EXIT

# wait_for FILE REGEX SECONDS: until a line of FILE matches.
wait_for() {
  i=0 n=$(($3 * 20))
  while [ $i -lt $n ]; do
    grep -Eq "$2" "$1" 2>/dev/null && return 0
    sleep 0.05; i=$((i + 1))
  done
  return 1
}
# wait_exit PID SECONDS: its exit status, or 124 (and killed) after the timeout.
wait_exit() {
  i=0 n=$(($2 * 20))
  while kill -0 "$1" 2>/dev/null; do
    i=$((i + 1))
    if [ $i -ge $n ]; then kill -9 "$1" 2>/dev/null; wait "$1" 2>/dev/null; return 124; fi
    sleep 0.05
  done
  wait "$1"
}
# candump_start IFACE LOG: candump -L in the background, registered before returning.
candump_start() {
  candump -L -r 4194304 "$1" >"$2" 2>&1 &
  CANDUMP=$!
  pids="$pids $CANDUMP"
  i=0
  until grep -q "^ *$1 " /proc/net/can/rcvlist_all 2>/dev/null; do
    i=$((i + 1)); [ $i -lt 100 ] || return 1; sleep 0.05
  done
}
candump_stop() { kill -INT "$CANDUMP" 2>/dev/null; wait_exit "$CANDUMP" 5 >/dev/null; cp "$L"/*.log "$W"/; }
# sim_start OUT ARGS...: the controller sim in the background, listening before returning.
sim_start() {
  out=$1; shift
  rm -f "$out.ready"
  bg "$SIM" --ready-file "$out.ready" "$@" >"$out" 2>&1
  SIMPID=$LAST
  i=0
  until [ -e "$out.ready" ]; do i=$((i + 1)); [ $i -lt 100 ] || return 1; sleep 0.05; done
}
# forge ID HEX: a cansend argument with a valid CRC-8 in byte 0 (HEX gives bytes 1..n-1).
forge() {
  python3 - "$1" "$2" <<'PY'
import sys
cid, body = int(sys.argv[1], 16), bytes.fromhex(sys.argv[2])
reg = 0xFF
for b in bytes([cid & 0xFF, cid >> 8]) + body:
    reg ^= b
    for _ in range(8):
        reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
print('%03X#%02X%s' % (cid, reg ^ 0xFF, body.hex().upper()))
PY
}

for tool in candump cansend python3 ip; do command -v $tool >/dev/null || { say "missing $tool"; exit 100; }; done
python3 -c 'import can' 2>/dev/null || { say "python3-can is not installed"; exit 100; }
[ -x "$DEMO" ] && [ -x "$SIM" ] || { say "missing $DEMO or $SIM (build them first)"; exit 100; }
# vcan0: CAN FD (MTU 72), vcan1: classic (MTU 16).
ip link set vcan1 down && ip link set vcan1 mtu 16 && ip link set vcan1 up || { say "cannot set up vcan1"; exit 100; }
ip link set vcan0 down && ip link set vcan0 mtu 72 && ip link set vcan0 up || { say "cannot set up vcan0"; exit 100; }
# Deep receive queues for candump and the sim (vcan delivers bursts at memory speed).
echo 8388608 >/proc/sys/net/core/rmem_max 2>/dev/null || true

# 1. Classic CAN: an obstacle appears at frame 12; the sim must see STOP within
#    one frame period (100 ms at 10 Hz) of that frame being sent; candump's log
#    decodes with the DBC (python-can + the DBC parsed in Python).
#    vcan1 is paced like a 500 kbit/s bus (tbf: 3704 frames/s of 16-byte CAN
#    skbs = 474 kbit/s of skb bytes, 32 frames of queue): vcan alone would
#    deliver a whole grid in one burst at memory speed.
name=classic-roundtrip-stop-and-dbc
tc qdisc add dev vcan1 root tbf rate 474kbit burst 256 limit 512 || fail $name "tc qdisc tbf"
candump_start vcan1 "$L/classic.log" || fail $name "candump did not start"
sim_start "$W/sim1.out" --can vcan1 $SLACK --expect-go --expect-stop-within 100 --expect-grids 5 --duration-ms 15000 ||
  fail $name "sim did not start"
timeout 30 "$DEMO" --can vcan1 $DSLACK --frames 20 --rate 10 --stop-from 12 --grid 24x32 --print-frames >"$W/demo1.out" 2>&1
demo_rc=$?
wait_exit "$SIMPID" 10; sim_rc=$?
candump_stop
tc qdisc del dev vcan1 root
sent=$(sed -n 's/^frame 12 realtime=\([0-9.]*\).*/\1/p' "$W/demo1.out")
got=$(sed -n 's/.*STOP why=command-stop .*rx_realtime=\([0-9.]*\).*/\1/p' "$W/sim1.out" | head -1)
if [ $demo_rc -ne 0 ] || [ $sim_rc -ne 0 ]; then
  fail $name "demo rc $demo_rc, sim rc $sim_rc"; cat "$W/sim1.out" "$W/demo1.out"
elif [ -z "$sent" ] || [ -z "$got" ]; then
  fail $name "no frame-12 send time ('$sent') or STOP receive time ('$got')"; cat "$W/sim1.out"
elif ! awk -v s="$sent" -v g="$got" 'BEGIN { d = g - s; printf "vcan: frame 12 sent -> STOP received: %.3f ms\n", d * 1000; exit !(d >= 0 && d < 0.100) }'; then
  fail $name "STOP not within one frame period of the frame"
elif ! $CHECK "$DBC" "$W/classic.log" --min-grids 15 --layout classic --demo-pattern --expect-stop-from 12 >"$W/dbc1.out" 2>&1; then
  fail $name "DBC check of candump's log"; cat "$W/dbc1.out"
else
  grep -h 'STOP why=command-stop' "$W/sim1.out" | head -1; cat "$W/dbc1.out"
  pass $name
fi
cleanup

# 2. CAN FD: grids in 64-byte FD frames, decoded from candump's log with the DBC.
name=fd-roundtrip-dbc
candump_start vcan0 "$L/fd.log" || fail $name "candump did not start"
sim_start "$W/sim2.out" --can vcan0 $SLACK --expect-go --expect-grids 8 --duration-ms 2500 || fail $name "sim did not start"
timeout 30 "$DEMO" --can vcan0 $DSLACK --frames 12 --rate 20 --grid 24x32 >"$W/demo2.out" 2>&1
demo_rc=$?
wait_exit "$SIMPID" 10; sim_rc=$?
candump_stop
if [ $demo_rc -ne 0 ] || [ $sim_rc -ne 0 ]; then
  fail $name "demo rc $demo_rc, sim rc $sim_rc"; cat "$W/sim2.out"
elif ! grep -q ' vcan0 202##' "$W/fd.log"; then
  fail $name "no FD grid frames in candump's log"
elif ! $CHECK "$DBC" "$W/fd.log" --min-grids 10 --layout fd --demo-pattern >"$W/dbc2.out" 2>&1; then
  fail $name "DBC check of candump's log"; cat "$W/dbc2.out"
else
  cat "$W/dbc2.out"; pass $name
fi
cleanup

# 3. The runtime is killed (SIGKILL: no goodbye): STOP within the heartbeat
#    timeout (300 ms here: 6 heartbeat periods, against TCG stalls).
name=kill-sender-stop-within-heartbeat-timeout
sim_start "$W/sim3.out" --can vcan0 --heartbeat-timeout-ms 300 --command-timeout-ms 2000 --expect-go \
  --expect-stop-within 400 --duration-ms 20000 --no-grids || fail $name "sim did not start"
bg "$DEMO" --can vcan0 $DSLACK --rate 10 --heartbeat-ms 50
demo=$LAST
if ! wait_for "$W/sim3.out" '\] GO$' 10; then
  fail $name "the sim never reached GO"; cat "$W/sim3.out"
else
  sleep 0.5
  # The clock is read in the process that sends the signal, right before it.
  killed=$(python3 -c 'import os, sys, time; t = time.time(); os.kill(int(sys.argv[1]), 9); print("%.6f" % t)' $demo)
  wait_exit "$SIMPID" 5; sim_rc=$?
  at=$(sed -n 's/.*STOP why=heartbeat-timeout .*at_realtime=\([0-9.]*\).*/\1/p' "$W/sim3.out" | head -1)
  if [ $sim_rc -ne 0 ] || [ -z "$at" ]; then
    fail $name "sim rc $sim_rc"; cat "$W/sim3.out"
  # The last heartbeat left at most one period (50 ms) before the kill; allow
  # two more for the emulated machine's scheduling jitter.
  elif ! awk -v k="$killed" -v a="$at" 'BEGIN { d = a - k; printf "vcan: kill -> STOP: %.1f ms (heartbeat timeout 300 ms + period 50 ms)\n", d * 1000; exit !(d > 0 && d <= 0.450) }'; then
    fail $name "STOP came too late after the kill"; cat "$W/sim3.out"
  else
    grep -h 'STOP why=heartbeat-timeout' "$W/sim3.out"; pass $name
  fi
fi
cleanup

# 4. The producer stalls (heartbeat thread alive): heartbeat says STALLED -> STOP.
#    And a FAULT state -> STOP.
name=stalled-and-fault-states-stop
sim_start "$W/sim4.out" --can vcan0 --heartbeat-timeout-ms 1000 --command-timeout-ms 3000 --expect-go --expect-stop-within 100 --duration-ms 10000 --no-grids ||
  fail $name "sim did not start"
bg "$DEMO" --can vcan0 --rate 10 --stall-from 10 --stall-budget-ms 300
wait_exit "$SIMPID" 12; sim_rc=$?
cleanup
sim_start "$W/sim5.out" --can vcan0 $SLACK --expect-go --expect-stop-within 100 --duration-ms 10000 --no-grids ||
  fail $name "sim did not start"
bg "$DEMO" --can vcan0 $DSLACK --rate 10 --fault-from 10
wait_exit "$SIMPID" 12; sim5_rc=$?
cleanup
if [ $sim_rc -ne 0 ] || ! grep -q 'state=STALLED faults=0x80' "$W/sim4.out" || ! grep -q 'STOP why=runtime-state' "$W/sim4.out"; then
  fail $name "stall: sim rc $sim_rc"; cat "$W/sim4.out"
elif [ $sim5_rc -ne 0 ] || ! grep -q 'state=FAULT faults=0x08' "$W/sim5.out" || ! grep -q 'STOP why=runtime-state' "$W/sim5.out"; then
  fail $name "fault: sim rc $sim5_rc"; cat "$W/sim5.out"
else
  grep -h -E 'state=(STALLED|FAULT)|STOP why=runtime' "$W/sim4.out" "$W/sim5.out"; pass $name
fi

# 5. Malformed, replayed and foreign frames (cansend) are rejected.
name=malformed-and-replayed-frames-rejected
hb5=$(forge 100 0501002A0C0007)        # heartbeat, counter 5: accepted (first: synchronises)
hb6=$(forge 100 0601002A0C0007)        # counter 6: accepted
hb1=$(forge 100 0101002A0C0007)        # counter 1 after 6: stale
hb2s9=$(forge 100 0209002A0C0007)      # counter 2 (after the adopted 1), state 9: field
cmd7=$(forge 080 0007000000FF00)       # command value 7: field
replay=$(grep -m1 ' vcan1 080#' "$W/classic.log" | awk '{print $3}')  # a real command from check 1
sim_start "$W/sim6.out" --can vcan1 --duration-ms 60000 --expect-reject crc --expect-reject length \
  --expect-reject counter-repeat:2 --expect-reject counter-stale --expect-reject field:2 --expect-reject unknown-id ||
  fail $name "sim did not start"
for f in "$hb5" "$hb5" "$hb6" "$hb1" "${hb6%??}00" "100#F905010000" "$hb2s9" "$cmd7" "123#00" "$replay" "$replay"; do
  cansend vcan1 "$f" || fail $name "cansend $f"
done
sleep 0.3
kill -TERM "$SIMPID"  # the sim then checks its expectations
wait_exit "$SIMPID" 10; sim_rc=$?
if [ $sim_rc -ne 0 ]; then
  fail $name "sim rc $sim_rc"; cat "$W/sim6.out"
else
  grep -h -E 'REJECT|summary' "$W/sim6.out"; pass $name
fi

# 6. While GO, one corrupted heartbeat (bad CRC) -> STOP at once.
name=corrupted-frame-while-go-stops
sim_start "$W/sim7.out" --can vcan0 $SLACK --expect-go --expect-stop-within 50 --expect-reject crc --duration-ms 10000 --no-grids ||
  fail $name "sim did not start"
bg "$DEMO" --can vcan0 $DSLACK --rate 10
if wait_for "$W/sim7.out" '\] GO$' 10; then
  cansend vcan0 100#00000100000000FF
  wait_exit "$SIMPID" 5; sim_rc=$?
  if [ $sim_rc -ne 0 ] || ! grep -q 'STOP why=heartbeat-invalid' "$W/sim7.out"; then
    fail $name "sim rc $sim_rc"; cat "$W/sim7.out"
  else
    grep -h 'STOP why' "$W/sim7.out"; pass $name
  fi
else
  fail $name "the sim never reached GO"; cat "$W/sim7.out"
fi
cleanup

# 7. Error frames (bus-off, then restarted) reach the heartbeat's CAN fault bits;
#    the interface goes down and comes back: the sender reopens it, GO again.
name=error-frames-and-link-down-up
sim_start "$W/sim8.out" --can vcan0 --duration-ms 9000 --no-grids || fail $name "sim did not start"
bg "$DEMO" --can vcan0 --rate 10 >"$W/demo8.out" 2>&1
demo=$LAST
ok=1
wait_for "$W/sim8.out" '\] GO$' 10 || { ok=0; fail $name "no GO"; }
cansend vcan0 20000040#0000000000000000
wait_for "$W/sim8.out" 'can_faults=0x10' 5 || { ok=0; fail $name "bus-off not reported in the heartbeat"; }
cansend vcan0 20000100#0000000000000000
wait_for "$W/sim8.out" 'HEARTBEAT state=OK faults=0x00 can_faults=0x00.*' 5 || true
n_go=$(grep -c '\] GO$' "$W/sim8.out")
ip link set vcan0 down; sleep 0.5; ip link set vcan0 up
i=0
while [ "$(grep -c '\] GO$' "$W/sim8.out")" -le "$n_go" ] && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
[ "$(grep -c '\] GO$' "$W/sim8.out")" -gt "$n_go" ] || { ok=0; fail $name "no GO after the interface came back"; }
kill -TERM $demo; wait_exit $demo 5 >/dev/null
wait_exit "$SIMPID" 15 >/dev/null
if [ $ok = 1 ] && grep -q 'bus-off' "$W/demo8.out" && grep -q 'link lost' "$W/demo8.out" &&
   grep -q 'reopened' "$W/demo8.out" && grep -q 'STOP why=heartbeat-timeout' "$W/sim8.out"; then
  grep -h -E 'bus-off|restarted|link|reopened|can_faults=0x[1-9]0|interface|STOP why=heartbeat-timeout' \
    "$W/demo8.out" "$W/sim8.out" | head -14
  pass $name
elif [ $ok = 1 ]; then
  fail $name "missing bus-off/link-lost/reopened/heartbeat-timeout lines"; cat "$W/demo8.out" "$W/sim8.out"
else
  cat "$W/demo8.out" "$W/sim8.out"
fi
cleanup

# 8. TX queue full (ENOBUFS, a throttling qdisc on classic vcan1): stale grid
#    frames are dropped, the STOP still arrives and every counter stays valid.
name=enobufs-drops-grids-not-the-stop
# 100 kbit/s of 16-byte CAN skbs is ~780 frames/s, a 24x32 grid at 20 Hz needs
# ~1940; the qdisc holds 16 frames, so a STOP waits behind at most ~20 ms of them.
if tc qdisc add dev vcan1 root tbf rate 100kbit burst 256 limit 256 2>"$W/tc.err"; then
  sim_start "$W/sim9.out" --can vcan1 $SLACK --expect-go --expect-stop-within 100 --duration-ms 15000 --no-grids ||
    fail $name "sim did not start"
  timeout 30 "$DEMO" --can vcan1 $DSLACK --rate 20 --frames 40 --stop-from 30 --grid 24x32 --print-frames >"$W/demo9.out" 2>&1
  wait_exit "$SIMPID" 10; sim_rc=$?
  tc qdisc del dev vcan1 root
  enobufs=$(sed -n 's/.* enobufs=\([0-9]*\).*/\1/p' "$W/demo9.out")
  dropped=$(sed -n 's/.* grid=\([0-9]*\)) stale=\([0-9]*\).*/\1 \2/p' "$W/demo9.out")
  sent=$(sed -n 's/^frame 30 realtime=\([0-9.]*\).*/\1/p' "$W/demo9.out")
  got=$(sed -n 's/.*STOP why=command-stop .*rx_realtime=\([0-9.]*\).*/\1/p' "$W/sim9.out" | head -1)
  if [ $sim_rc -ne 0 ] || [ "${enobufs:-0}" -eq 0 ] || [ "$dropped" = "0 0" ] || grep -q 'REJECT .*counter' "$W/sim9.out"; then
    fail $name "sim rc $sim_rc, enobufs '$enobufs', grid drops (superseded stale) '$dropped'"; cat "$W/sim9.out" "$W/demo9.out"
  elif ! awk -v s="$sent" -v g="$got" 'BEGIN { d = g - s; printf "vcan: frame 30 -> STOP received under ENOBUFS: %.3f ms\n", d * 1000; exit !(s > 0 && d >= 0 && d < 0.100) }'; then
    fail $name "STOP delayed more than 100 ms behind the full queue"; cat "$W/sim9.out"
  else
    say "ENOBUFS results: $enobufs; grid frames dropped (superseded, stale): $dropped"
    grep -h 'STOP why=command-stop' "$W/sim9.out"; pass $name
  fi
else
  fail $name "tc qdisc tbf not available: $(cat "$W/tc.err")"
fi
cleanup

# 9-11. The real pipeline: `synet run` (camera frames from a folder at 10 Hz ->
# model -> grid -> corridor STOP) on the paced classic bus.
if [ -n "$SYNET" ]; then
  OBST=$FIXTURES/obstacle CLEAR=$FIXTURES/clear
  K=$(cat "$OBST/first_obstacle_seq" 2>/dev/null)
  # 9. The frame that first shows the obstacle in the corridor -> STOP at the
  #    controller within one frame period (100 ms) of that frame's capture;
  #    candump's log of the run decodes with the DBC (python-can).
  name=synet-run-obstacle-stop-within-one-frame
  if [ ! -x "$SYNET" ] || [ -z "$K" ]; then
    fail $name "missing $SYNET or the fixtures in $FIXTURES"
  else
    tc qdisc add dev vcan1 root tbf rate 474kbit burst 256 limit 512 || fail $name "tc qdisc tbf"
    candump_start vcan1 "$L/synet_run.log" || fail $name "candump did not start"
    sim_start "$W/sim10.out" --can vcan1 $SLACK --expect-go --expect-stop-within 100 --duration-ms 30000 --no-grids ||
      fail $name "sim did not start"
    timeout 60 "$SYNET" run -m "$OBST/color_features.onnx" -s "$OBST/frames" -c "$OBST/robot.yaml" --can vcan1 --fps 10 \
      --no-status --frame-log "$W/run_frames.log" >"$W/run10.out" 2>&1
    run_rc=$?
    wait_exit "$SIMPID" 10; sim_rc=$?
    candump_stop
    tc qdisc del dev vcan1 root
    sent=$(sed -n "s/^frame $K capture_realtime=\([0-9.]*\) .*/\1/p" "$W/run_frames.log")
    stop_line=$(grep -m1 'STOP why=command-stop' "$W/sim10.out")
    got=$(echo "$stop_line" | sed -n 's/.*rx_realtime=\([0-9.]*\).*/\1/p')
    if [ $run_rc -ne 0 ] || [ $sim_rc -ne 0 ]; then
      fail $name "synet run rc $run_rc, sim rc $sim_rc"; cat "$W/sim10.out" "$W/run10.out"
    elif ! echo "$stop_line" | grep -q "reasons=obstacle source_frame=$K "; then
      fail $name "the first STOP after GO is not the obstacle STOP of frame $K: '$stop_line'"; cat "$W/sim10.out" "$W/run_frames.log"
    elif [ -z "$sent" ] || [ -z "$got" ]; then
      fail $name "no capture time of frame $K ('$sent') or STOP receive time ('$got')"; cat "$W/sim10.out"
    elif ! awk -v s="$sent" -v g="$got" -v k="$K" 'BEGIN { d = g - s; printf "vcan: synet run: frame %d captured -> STOP received by the controller: %.3f ms (frame period 100 ms)\n", k, d * 1000; exit !(d >= 0 && d < 0.100) }'; then
      fail $name "STOP not within one frame period of the frame"; cat "$W/run_frames.log"
    elif ! $CHECK "$DBC" "$W/synet_run.log" --min-grids 20 --layout classic --expect-stop-from "$K" >"$W/dbc10.out" 2>&1; then
      fail $name "DBC check of candump's log"; cat "$W/dbc10.out"
    else
      echo "$stop_line"; cat "$W/dbc10.out"; pass $name
    fi
    cleanup
  fi

  # 10. synet run killed (SIGKILL) while GO -> the controller stops within the
  #     heartbeat timeout (300 ms + one 50 ms heartbeat period + TCG slack).
  name=synet-run-killed-stop-within-heartbeat-timeout
  sim_start "$W/sim11.out" --can vcan0 --heartbeat-timeout-ms 300 --command-timeout-ms 2000 --expect-go \
    --expect-stop-within 400 --duration-ms 30000 --no-grids || fail $name "sim did not start"
  bg "$SYNET" run -m "$CLEAR/color_features.onnx" -s "$CLEAR/frames" -c "$CLEAR/robot.yaml" --can vcan0 --fps 10 --loop --no-status
  run=$LAST
  if ! wait_for "$W/sim11.out" '\] GO$' 20; then
    fail $name "the sim never reached GO"; cat "$W/sim11.out"
  else
    sleep 0.5
    killed=$(python3 -c 'import os, sys, time; t = time.time(); os.kill(int(sys.argv[1]), 9); print("%.6f" % t)' $run)
    wait_exit "$SIMPID" 5; sim_rc=$?
    at=$(sed -n 's/.*STOP why=heartbeat-timeout .*at_realtime=\([0-9.]*\).*/\1/p' "$W/sim11.out" | head -1)
    if [ $sim_rc -ne 0 ] || [ -z "$at" ]; then
      fail $name "sim rc $sim_rc"; cat "$W/sim11.out"
    elif ! awk -v k="$killed" -v a="$at" 'BEGIN { d = a - k; printf "vcan: synet run killed -> STOP: %.1f ms (heartbeat timeout 300 ms + period 50 ms)\n", d * 1000; exit !(d > 0 && d <= 0.450) }'; then
      fail $name "STOP came too late after the kill"; cat "$W/sim11.out"
    else
      grep -h 'STOP why=heartbeat-timeout' "$W/sim11.out"; pass $name
    fi
  fi
  cleanup

  # 11. `synet replay --can`: the recorded run put back on a bus reaches the
  #     controller with the same obstacle STOP.
  name=synet-replay-on-the-bus
  sim_start "$W/sim12.out" --can vcan0 $SLACK --expect-go --expect-stop-within 100 --duration-ms 30000 --no-grids ||
    fail $name "sim did not start"
  timeout 60 "$SYNET" replay "$W/synet_run.log" --can vcan0 --quiet >"$W/replay12.out" 2>&1
  replay_rc=$?
  wait_exit "$SIMPID" 10; sim_rc=$?
  if [ $replay_rc -ne 0 ] || [ $sim_rc -ne 0 ]; then
    fail $name "replay rc $replay_rc, sim rc $sim_rc"; cat "$W/replay12.out" "$W/sim12.out"
  elif ! grep -q "STOP why=command-stop .*reasons=obstacle source_frame=$K " "$W/sim12.out"; then
    fail $name "no obstacle STOP for frame $K"; cat "$W/sim12.out"
  else
    cat "$W/replay12.out"; grep -h 'STOP why=command-stop' "$W/sim12.out"; pass $name
  fi
  cleanup
else
  say "synet run checks not requested (no synet program given)"
fi

say "$failures check(s) failed"
exit $failures
