#!/bin/sh
# The bundled demo model on the bundled sample (models/bundled/sample):
#   1. `synet eval` prints the paper's metric set and the demo model is clearly better than
#      chance: AUROC >= MIN_AUROC and MaxF >= MIN_MAXF (the trained model reaches AUROC 0.817, see
#      models/train/README.md; the untrained lort_tiny.onnx gets about 0.58 here);
#   2. `synet run` processes all 12 frames and is at STOP (obstacle) on the last 4, where two
#      walkers are in the corridor. (The demo model does not yet keep the clear frames 2-6 at GO:
#      a few corridor cells near the grass edge score just under the default blocked level.)
# usage: demo_model_test.sh SYNET MODEL SAMPLE_DIR WORK_DIR MIN_AUROC MIN_MAXF
set -eu
synet=$1 model=$2 sample=$3 work=$4 min_auroc=$5 min_maxf=$6
rm -rf "$work" && mkdir -p "$work"

"$synet" eval -m "$model" --images "$sample/images" --masks "$sample/masks" --objects "$sample/objects" \
  --json "$work/metrics.json" > "$work/eval.txt"
cat "$work/eval.txt"
for col in AUROC MaxF AP; do
  grep -q "$col" "$work/eval.txt" || { echo "FAIL: eval table has no $col column"; exit 1; }
done
grep -q '"images":12' "$work/metrics.json" || { echo "FAIL: eval did not use all 12 sample images"; exit 1; }
value() { sed -n "s/.*\"$1\":\([-0-9.e]*\).*/\1/p" "$work/metrics.json"; }
auroc=$(value auroc) maxf=$(value maxf)
echo "AUROC $auroc (bar $min_auroc), MaxF $maxf (bar $min_maxf)"
awk -v a="$auroc" -v b="$min_auroc" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }' || { echo "FAIL: AUROC below the bar"; exit 1; }
awk -v a="$maxf" -v b="$min_maxf" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }' || { echo "FAIL: MaxF below the bar"; exit 1; }

"$synet" run -m "$model" -s "$sample/images" --can stdout --fps 0 --no-status --threads 2 > "$work/run.txt"
cat "$work/run.txt"
frames=$(grep -c '^frame ' "$work/run.txt")
[ "$frames" -eq 12 ] || { echo "FAIL: $frames frames, want 12"; exit 1; }
last_stop=$(grep '^frame ' "$work/run.txt" | tail -4 | grep -c 'STOP reason=obstacle' || true)
[ "$last_stop" -eq 4 ] || { echo "FAIL: only $last_stop of the last 4 frames are STOP for an obstacle"; exit 1; }
echo "PASS: metrics above the bars, STOP once the walkers are in the corridor"
