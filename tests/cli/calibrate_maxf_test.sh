#!/bin/sh
# `synet calibrate --masks DIR --max-maxf-drop D` on the demo model and the bundled sample:
#   1. with D = 0 the INT8 model's held-out MaxF must not fall below FP32's;
#      and when the all-INT8 model did fall below, layers must have gone back to FP32;
#   2. the MaxF calibrate reports, for FP32 and for the INT8 model it wrote, equals what
#      `synet eval` measures on the same held-out images (the default: every 5th), so the
#      rule is judged on the metric users see;
#   3. bad use: --max-maxf-drop without --masks, and held-out images without masks, are errors.
# usage: calibrate_maxf_test.sh SYNET MODEL SAMPLE_DIR WORK_DIR
set -eu
synet=$1 model=$2 sample=$3 work=$4
rm -rf "$work" && mkdir -p "$work/held" "$work/nomasks"

"$synet" calibrate "$model" --images "$sample/images" --masks "$sample/masks" --max-maxf-drop 0 \
  -o "$work/int8.synet" > "$work/cal.txt"
cat "$work/cal.txt"
line=$(grep '^MaxF on the 2 held-out masks' "$work/cal.txt") || { echo "FAIL: no MaxF line"; exit 1; }
fp32=$(echo "$line" | sed -n 's/.*FP32 \([0-9.]*\), INT8.*/\1/p')
int8=$(echo "$line" | sed -n 's/.*INT8 \([0-9.]*\) (drop.*/\1/p')
echo "calibrate: FP32 MaxF $fp32, INT8 MaxF $int8"
awk -v a="$int8" -v b="$fp32" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }' || { echo "FAIL: INT8 MaxF below FP32's with --max-maxf-drop 0"; exit 1; }
all=$(echo "$line" | sed -n 's/.*all-INT8 drop \([-0-9.]*\)).*/\1/p')
if awk -v d="$all" 'BEGIN { exit !(d + 0 > 0) }'; then
  grep -q 'sensitive (mixed precision)' "$work/cal.txt" || { echo "FAIL: all-INT8 dropped $all but no layer went back"; exit 1; }
  echo "mixed precision: all-INT8 dropped $all, $(grep -c 'sensitive (mixed precision)' "$work/cal.txt") layer(s) back in FP32"
fi

ls "$sample/images" | sort | awk 'NR % 5 == 0' | while read -r f; do cp "$sample/images/$f" "$work/held/"; done
"$synet" eval -m "$model" -m "$work/int8.synet" --images "$work/held" --masks "$sample/masks" > "$work/eval.txt"
cat "$work/eval.txt"
# The table's rows: name AUROC MaxF ...; the first is the FP32 model, the second the INT8 one.
e_fp32=$(awk '$2 ~ /^[0-9.]+$/ { print $3; exit }' "$work/eval.txt")
e_int8=$(awk '$2 ~ /^[0-9.]+$/ { n++; if (n == 2) { print $3; exit } }' "$work/eval.txt")
echo "eval: FP32 MaxF $e_fp32, INT8 MaxF $e_int8"
[ "$e_fp32" = "$fp32" ] || { echo "FAIL: calibrate's FP32 MaxF $fp32 differs from eval's $e_fp32"; exit 1; }
[ "$e_int8" = "$int8" ] || { echo "FAIL: calibrate's INT8 MaxF $int8 differs from eval's $e_int8"; exit 1; }

if "$synet" calibrate "$model" --images "$sample/images" --max-maxf-drop 0.01 -o "$work/x.synet" 2> "$work/e1.txt"; then
  echo "FAIL: --max-maxf-drop without --masks was accepted"; exit 1
fi
grep -q 'go together' "$work/e1.txt" || { cat "$work/e1.txt"; echo "FAIL: unclear error"; exit 1; }
if "$synet" calibrate "$model" --images "$sample/images" --masks "$work/nomasks" --max-maxf-drop 0.01 \
  -o "$work/x.synet" 2> "$work/e2.txt"; then
  echo "FAIL: held-out images without masks were accepted"; exit 1
fi
grep -q 'no mask in' "$work/e2.txt" || { cat "$work/e2.txt"; echo "FAIL: unclear error"; exit 1; }
echo "PASS"
