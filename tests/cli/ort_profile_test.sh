#!/bin/sh
# ort_profile_test.sh ORT_DIR MODEL.onnx WORKDIR: bench/ort/ort_bench.mjs
# --profile writes ONNX Runtime's per-node profile and names it, and
# ort_profile_table.mjs turns it into the per-node table (and refuses a file
# that is not a profile). Never checks speed. Skips (77) without Node.js or
# onnxruntime-node, except under SYNET_REQUIRE_ACCEPTANCE=1.
set -u
ort=$1
model=$2
work=$3
fail() { echo "FAIL: $*"; exit 1; }
if ! command -v node >/dev/null 2>&1 || [ ! -d "$ort/node_modules/onnxruntime-node" ]; then
  [ "${SYNET_REQUIRE_ACCEPTANCE:-0}" = 1 ] && fail "onnxruntime-node is not installed (scripts/install_bench_deps.sh)"
  echo "skip: onnxruntime-node is not installed"; exit 77
fi
rm -rf "$work" && mkdir -p "$work"

node "$ort/ort_bench.mjs" --model "$model" --threads 1 --warmup 2 --runs 4 --profile "$work/prof" > "$work/run.jsonl" \
  || fail "ort_bench --profile exited $?: $(cat "$work/run.jsonl")"
file=$(sed -n 's/^{"profile":"\(.*\)"}$/\1/p' "$work/run.jsonl")
[ -n "$file" ] && [ -s "$file" ] || fail "no profile file named in: $(cat "$work/run.jsonl")"
tail -n 1 "$work/run.jsonl" | grep -q '"done":true' || fail "run did not finish"

node "$ort/ort_profile_table.mjs" "$file" --skip 2 > "$work/table.txt" || fail "ort_profile_table exited $?"
cat "$work/table.txt"
grep -Eq '^ +[0-9]+\.[0-9]{3} +[0-9.]+% +Conv ' "$work/table.txt" || fail "no Conv row"
tail -n 1 "$work/table.txt" | grep -Eq '^nodes [1-9][0-9]*, .* over 4 runs$' || fail "summary line: runs after --skip 2"

echo '{"not":"a profile"}' > "$work/bad.json"
if node "$ort/ort_profile_table.mjs" "$work/bad.json" 2> "$work/bad.txt"; then fail "accepted a non-profile"; fi
grep -q 'not an ONNX Runtime profile' "$work/bad.txt" || fail "unclear error: $(cat "$work/bad.txt")"
echo "ok"
