#!/bin/sh
# bench_test.sh SYNET MODEL.onnx WORKDIR: checks the shape of `synet bench`
# output (--json, --profile, --trace, and --compare going on when the other
# frameworks are unavailable). Never checks speed: timings are noise here.
set -u
synet=$1
model=$2
work=$3
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

# Machine-readable stats, profile and trace in one run.
"$synet" bench "$model" --runs 3 --warmup 1 --threads 2 --profile --profile-runs 2 \
  --trace "$work/trace.json" --json > "$work/bench.json" || fail "bench --json exited $?"
cat "$work/bench.json"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$work/bench.json" "$work/trace.json" "$model" <<'PY' || exit 1
import json, sys
b = json.load(open(sys.argv[1]))
t = json.load(open(sys.argv[2]))
def check(cond, what):
    if not cond:
        print("FAIL:", what); sys.exit(1)
check(b["model"] == sys.argv[3] and b["threads"] == 2 and b["runs"] == 3, "model/threads/runs")
lat = b["latency"]
for k in ("min_ms", "p50_ms", "p90_ms", "p99_ms", "max_ms", "mean_ms", "sd_ms", "fps"):
    check(isinstance(lat.get(k), (int, float)), "latency." + k)
check(lat["runs"] == 3, "latency.runs")
check(0 < lat["min_ms"] <= lat["p50_ms"] <= lat["p90_ms"] <= lat["p99_ms"] <= lat["max_ms"], "percentiles ordered")
for k in ("arena_bytes", "weight_bytes", "peak_rss_kb"):
    check(b[k] > 0, k)
p = b["profile"]
nodes = p["nodes"]
check(p["runs"] == 2 and len(nodes) > 0, "profile nodes")
check(all(nodes[i]["ms"] >= nodes[i + 1]["ms"] for i in range(len(nodes) - 1)), "nodes sorted by time")
check(sorted(n["index"] for n in nodes) == list(range(len(nodes))), "each node once")
check(abs(sum(n["share"] for n in nodes) - 1) < 1e-3, "shares sum to 1")
check(sum(n["macs"] for n in nodes) == p["total_macs"] > 0, "MACs add up")
check(any(o["op"] == "Conv" and o["macs"] > 0 for o in p["op_types"]), "per-type totals")
ev = [e for e in t["traceEvents"] if e["ph"] == "X"]
check(len(ev) == len(nodes), "one trace event per node")
for e in ev:
    check(all(k in e for k in ("name", "ts", "dur", "pid", "tid")) and e["dur"] >= 0, "trace event fields")
check(all(ev[i]["ts"] <= ev[i + 1]["ts"] for i in range(len(ev) - 1)), "trace events in order")
print("json/profile/trace OK:", len(nodes), "nodes")
PY
else
  grep -q '"p99_ms"' "$work/bench.json" || fail "no p99_ms in --json"
  grep -q '"traceEvents"' "$work/trace.json" || fail "no traceEvents in the trace"
fi

# The human-readable profile.
"$synet" bench "$model" --runs 2 --warmup 0 --profile --profile-runs 1 > "$work/bench.txt" || fail "bench --profile"
for want in "latency ms min" "per-op profile" "GFLOP/s" "per op type" "peak RSS"; do
  grep -q "$want" "$work/bench.txt" || fail "--profile output lacks '$want'"
done

# --compare keeps going when ONNX Runtime cannot start (no node here on
# purpose); OpenCV DNN runs if this synet was built with it.
"$synet" bench "$model" --runs 2 --warmup 0 --compare --block 1 --node /nonexistent/node --json \
  > "$work/compare.json" || fail "--compare must not fail when a framework is unavailable"
cat "$work/compare.json"
grep -q '"name":"ONNX Runtime","version":"","ok":false,"error":"not available' "$work/compare.json" \
  || fail "--compare should report ONNX Runtime as not available"
grep -q '"name":"synet","version":"","ok":true' "$work/compare.json" || fail "--compare lost synet's result"

# --without leaves a framework out (reported as such, synet still timed);
# only opencv and ort are names, and only with --compare.
"$synet" bench "$model" --runs 2 --warmup 0 --compare --block 1 --without opencv --without ort --json \
  > "$work/without.json" || fail "--compare --without exited $?"
grep -q '"name":"OpenCV DNN","version":"[^"]*","ok":false,"error":"left out (--without opencv)"' "$work/without.json" \
  || fail "--without opencv should report OpenCV DNN as left out: $(cat "$work/without.json")"
grep -q '"name":"ONNX Runtime","version":"","ok":false,"error":"left out (--without ort)"' "$work/without.json" \
  || fail "--without ort should report ONNX Runtime as left out"
grep -q '"name":"synet","version":"","ok":true' "$work/without.json" || fail "--without lost synet's result"
out=$("$synet" bench "$model" --runs 2 --compare --without gpu 2>&1) && fail "--without gpu was accepted"
echo "$out" | grep -q "opencv or ort" || fail "unclear --without error: $out"
out=$("$synet" bench "$model" --runs 2 --without ort 2>&1) && fail "--without outside --compare was accepted"
echo "$out" | grep -q "add --compare" || fail "unclear --without error: $out"

# --settle takes a number of milliseconds, 0 included; anything else is refused.
"$synet" bench "$model" --runs 2 --warmup 0 --compare --block 1 --settle 0 --node /nonexistent/node --json \
  > /dev/null || fail "--settle 0 must be accepted"
out=$("$synet" bench "$model" --runs 2 --compare --settle -5 2>&1) && fail "--settle -5 was accepted"
echo "$out" | grep -q -- "--settle" || fail "a bad --settle should be named in the error: $out"

# A .synet model needs the ONNX file to compare against.
out=$("$synet" bench "$work/missing.synet" --compare 2>&1) && fail "--compare on .synet without --onnx succeeded"
echo "$out" | grep -q "needs --onnx" || fail "unclear error: $out"
# --baseline: a second model in the same rotation, with its own row and
# ratio (here the same model converted, so the inputs match).
"$synet" convert "$model" -o "$work/baseline.synet" > /dev/null || fail "convert for --baseline"
"$synet" bench "$model" --runs 2 --warmup 0 --compare --block 1 --node /nonexistent/node \
  --baseline "$work/baseline.synet" --json > "$work/baseline.json" || fail "--compare --baseline exited $?"
grep -q '"name":"synet baseline","version":"baseline.synet","ok":true' "$work/baseline.json" \
  || fail "--baseline lost its row"
grep -q '"synet/baseline":{"p50":' "$work/baseline.json" || fail "--baseline lost its ratio"
# The paired block ratios: 5 runs in blocks of 2 are 3 blocks (the last one
# run), and their median lies within their range.
"$synet" bench "$model" --runs 5 --warmup 0 --compare --block 2 --node /nonexistent/node \
  --baseline "$work/baseline.synet" --json > "$work/blocks.json" || fail "--compare --block 2 exited $?"
grep -Eq '"synet/baseline":\{[^}]*"blocks":\{"count":3,' "$work/blocks.json" || fail "expected 3 paired blocks"
if command -v python3 >/dev/null 2>&1; then
  python3 -c '
import json, sys
b = json.load(open(sys.argv[1]))["compare"]["ratios"]["synet/baseline"]["blocks"]
assert b["count"] == 3 and 0 < b["min"] <= b["median"] <= b["max"], b
' "$work/blocks.json" || fail "paired block ratios out of order"
fi
"$synet" bench "$model" --runs 2 --warmup 0 --compare --block 1 --node /nonexistent/node \
  --baseline "$work/baseline.synet" > "$work/baseline.txt" || fail "--compare --baseline (text) exited $?"
grep -q "synet / synet baseline p50" "$work/baseline.txt" || fail "--baseline lost its ratio line"
grep -q "block p50s paired: median .* over 2 blocks" "$work/baseline.txt" || fail "lost the paired block line"
out=$("$synet" bench "$model" --runs 2 --baseline "$work/baseline.synet" 2>&1) && fail "--baseline without --compare ran"
echo "$out" | grep -q "add --compare" || fail "unclear error: $out"
out=$("$synet" bench "$model" --runs 2 --compare --node /nonexistent/node --baseline "$work/none.synet" 2>&1) \
  && fail "a missing --baseline file ran"
echo "$out" | grep -q "baseline.*none.synet" || fail "unclear error: $out"

# --floor: a register-only FMA loop after every timed run, sized to the
# model's latency (within 4x either way, so a broken calibration fails
# while a busy machine does not), and its spread beside synet's.
"$synet" bench "$model" --runs 6 --warmup 1 --threads 2 --floor --json > "$work/floor.json" || fail "--floor exited $?"
cat "$work/floor.json"
if command -v python3 >/dev/null 2>&1; then
  python3 -c '
import json, sys
b = json.load(open(sys.argv[1]))
f = b["floor"]
assert f["threads"] == 2 and f["loop"].startswith("fma_") and f["iters"] > 0, f
assert f["latency"]["runs"] == 6 and b["latency"]["runs"] == 6, f
assert 0.25 < f["latency"]["p50_ms"] / b["latency"]["p50_ms"] < 4, (f["latency"], b["latency"])
assert abs(f["p99_over_p50"] - f["latency"]["p99_ms"] / f["latency"]["p50_ms"]) < 1e-3, f
assert abs(f["synet_p99_over_p50"] - b["latency"]["p99_ms"] / b["latency"]["p50_ms"]) < 1e-3, f
' "$work/floor.json" || fail "--floor JSON"
else
  grep -q '"floor":{"loop":"fma_' "$work/floor.json" || fail "no floor in --json"
fi
"$synet" bench "$model" --runs 3 --warmup 0 --floor > "$work/floor.txt" || fail "--floor (text) exited $?"
grep -q "^floor ms   min" "$work/floor.txt" || fail "--floor lost its latency line"
grep -q "^p99 / p50  synet .*, floor " "$work/floor.txt" || fail "--floor lost its spread line"
out=$("$synet" bench "$model" --runs 2 --floor --compare 2>&1) && fail "--floor with --compare ran"
echo "$out" | grep -q "without --compare" || fail "unclear --floor error: $out"
echo "bench CLI OK"
