#!/bin/sh
# The bundled demo model on the bundled sample (models/bundled/sample):
#   1. `synet eval` prints the paper's metric set and the demo model is clearly better than
#      chance: AUROC >= MIN_AUROC and MaxF >= MIN_MAXF (the trained model reaches AUROC 0.85
#      here; the untrained lort_tiny.onnx about 0.57);
#   2. `synet run` with the demo's robot.yaml: GO on the clear frames 1-6, STOP (obstacle) from
#      frame 7, where walkers enter the corridor, to the end;
#   3. INT8: `synet calibrate` on the bundled calibration frames, then FP32 and INT8 side by
#      side in one `synet eval`: the INT8 MaxF within 0.005 of FP32's; its density,
#      object-centric FPR and PR plots are valid 640x420 PNGs.
# usage: demo_model_test.sh SYNET MODEL CONFIG SAMPLE_DIR CALIB_DIR WORK_DIR MIN_AUROC MIN_MAXF
set -eu
synet=$1 model=$2 config=$3 sample=$4 calib=$5 work=$6 min_auroc=$7 min_maxf=$8
rm -rf "$work" && mkdir -p "$work"

"$synet" eval -m "$model" --images "$sample/images" --masks "$sample/masks" --objects "$sample/objects" \
  --json "$work/metrics.json" > "$work/eval.txt"
cat "$work/eval.txt"
for col in AUROC MaxF AP PRE REC FPR FNR; do
  grep -q "$col" "$work/eval.txt" || { echo "FAIL: eval table has no $col column"; exit 1; }
done
grep -q '"images":12' "$work/metrics.json" || { echo "FAIL: eval did not use all 12 sample images"; exit 1; }
value() { sed -n "s/.*\"$2\":\([-0-9.e]*\).*/\1/p" "$1" | head -1; }
auroc=$(value "$work/metrics.json" auroc) maxf=$(value "$work/metrics.json" maxf)
echo "AUROC $auroc (bar $min_auroc), MaxF $maxf (bar $min_maxf)"
awk -v a="$auroc" -v b="$min_auroc" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }' || { echo "FAIL: AUROC below the bar"; exit 1; }
awk -v a="$maxf" -v b="$min_maxf" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }' || { echo "FAIL: MaxF below the bar"; exit 1; }

# The frame budget is the robot's (100 ms); sanitizer builds run the model several times slower,
# and a deadline STOP there would hide what this checks, so the test gives it 10 s.
sed 's/frame_budget_ms: *[0-9.]*/frame_budget_ms: 10000/' "$config" > "$work/config.yaml"
grep -q 'frame_budget_ms: 10000' "$work/config.yaml" || { echo "FAIL: no frame_budget_ms in $config"; exit 1; }
"$synet" run -m "$model" -s "$sample/images" -c "$work/config.yaml" --can stdout --fps 0 --no-status --threads 2 > "$work/run.txt"
cat "$work/run.txt"
frames=$(grep -c '^frame ' "$work/run.txt")
[ "$frames" -eq 12 ] || { echo "FAIL: $frames frames, want 12"; exit 1; }
for f in 1 2 3 4 5 6; do
  grep -q "^frame $f GO " "$work/run.txt" || { echo "FAIL: frame $f (clear corridor) is not GO"; exit 1; }
done
for f in 7 8 9 10 11 12; do
  grep -q "^frame $f STOP reason=obstacle" "$work/run.txt" || { echo "FAIL: frame $f (walkers in the corridor) is not an obstacle STOP"; exit 1; }
done

"$synet" calibrate "$model" --images "$calib" --holdout 0 -o "$work/demo_int8.synet" > "$work/calibrate.txt" 2>&1
cat "$work/calibrate.txt"
"$synet" eval -m "$model" -m "$work/demo_int8.synet" --images "$sample/images" --masks "$sample/masks" \
  --objects "$sample/objects" --json "$work/both.json" --density "$work/density.png" --fpr-plot "$work/fpr.png" \
  --pr-curve "$work/pr.png" > "$work/both.txt"
cat "$work/both.txt"
# The pictures are valid PNGs of the plot size (640x420): the signature, then IHDR's width and height.
png_size() { od -An -tu1 -N24 "$1" | tr -s ' \n' ' ' | awk '{ if ($1 != 137 || $2 != 80 || $3 != 78 || $4 != 71) print "bad"; else printf "%dx%d\n", (($17 * 256 + $18) * 256 + $19) * 256 + $20, (($21 * 256 + $22) * 256 + $23) * 256 + $24 }'; }
for f in density fpr pr; do
  got=$(png_size "$work/$f.png")
  [ "$got" = "640x420" ] || { echo "FAIL: $f.png is '$got', want a 640x420 PNG"; exit 1; }
done
fp32=$(sed -n 's/.*"maxf":\([-0-9.e]*\).*"maxf":.*/\1/p' "$work/both.json")
int8=$(sed -n 's/.*"maxf":.*"maxf":\([-0-9.e]*\).*/\1/p' "$work/both.json")
echo "MaxF FP32 $fp32, INT8 $int8"
awk -v a="$fp32" -v b="$int8" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && b != "" && d <= 0.005) }' ||
  { echo "FAIL: INT8 MaxF differs from FP32 by more than 0.005"; exit 1; }
echo "PASS: metrics above the bars, GO while clear and STOP once walkers enter the corridor, INT8 MaxF within 0.005"
