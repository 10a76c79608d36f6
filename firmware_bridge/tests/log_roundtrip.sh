#!/bin/sh
# Host-only CAN checks (no CAN in the kernel needed): synet-bridge-demo writes
# candump logs through the log: transport (classic and CAN FD); python-can
# reads them back and their signals decode as the DBC says (check_dbc_log.py
# parses the DBC itself); the controller sim replays them.
#   log_roundtrip.sh BIN_DIR SRC_DIR WORK_DIR
set -eu
BIN=$1 SRC=$2 W=$3
rm -rf "$W" && mkdir -p "$W"
# Debian's python3-can lives in /usr/bin/python3 (a pyenv/venv python3 may shadow it).
PY=
for p in ${SYNET_PYTHON:-} python3 /usr/bin/python3; do
  if "$p" -c 'import can' 2>/dev/null; then PY=$p; break; fi
done
[ -n "$PY" ] || { echo "log_roundtrip: python3-can is not installed (scripts/install_deps.sh --test)" >&2; exit 1; }
run() { echo "+ $*"; "$@"; }
run timeout 60 "$BIN/synet-bridge-demo" --can "log:$W/classic.log" --frames 15 --rate 50 --stop-from 10 --grid 24x32 >/dev/null
run timeout 60 "$PY" "$SRC/tests/check_dbc_log.py" "$SRC/synet_bridge.dbc" "$W/classic.log" --min-grids 15 \
  --layout classic --demo-pattern --expect-stop-from 10
run timeout 60 "$BIN/synet-bridge-demo" --can "log:$W/fd.log" --log-fd --frames 8 --rate 50 --grid 40x40 >/dev/null
run timeout 60 "$PY" "$SRC/tests/check_dbc_log.py" "$SRC/synet_bridge.dbc" "$W/fd.log" --min-grids 8 --layout fd --demo-pattern
# Replayed on the log's own clock: GO after the start-up heartbeats, STOP at the
# obstacle command (the replay ends there), 10 grids by then.
run timeout 60 "$BIN/synet-controller-sim" --log "$W/classic.log" --expect-go --expect-stop-within 1 --expect-grids 10 \
  --no-grids >"$W/sim.out"
cat "$W/sim.out"
grep -q 'STOP why=command-stop' "$W/sim.out"
# A corrupted log line is reported with its line number.
sed '5s/#\(..\)/#00/' "$W/classic.log" >"$W/bad.log"
if timeout 60 "$PY" "$SRC/tests/check_dbc_log.py" "$SRC/synet_bridge.dbc" "$W/bad.log" >"$W/bad.out" 2>&1; then
  echo "log_roundtrip: the DBC check accepted a corrupted CRC" >&2; exit 1
fi
grep -q 'CRC' "$W/bad.out"
echo "log_roundtrip: OK"
