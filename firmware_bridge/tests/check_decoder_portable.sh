#!/bin/sh
# The controller-side decoder must build as plain C99 with strict warnings and
# use nothing from libc but memcpy/memset (no heap, no OS calls):
#   1. each decoder/*.c compiles with -std=c99 -Wall -Wextra -Werror -pedantic;
#   2. it includes only <stdint.h>, <stddef.h>, <string.h> (and its own headers);
#   3. the objects' undefined symbols, minus what they define, are memcpy/memset/memcmp;
#   4. if a 32-bit bare-metal compiler (arm-none-eabi-gcc) is installed, it builds there too.
# usage: check_decoder_portable.sh CC DECODER_DIR OUT_DIR [NM]
set -eu
cc=$1 dir=$2 out=$3 nm=${4:-nm}
mkdir -p "$out"
fail() { echo "check_decoder_portable: FAILED: $*" >&2; exit 1; }

for src in "$dir"/*.c; do
  "$cc" -std=c99 -Wall -Wextra -Werror -pedantic -O2 -c "$src" -o "$out/$(basename "$src" .c).o" ||
    fail "$src does not compile as strict C99"
done

bad=$(grep -h '^#include <' "$dir"/*.c "$dir"/*.h | grep -v -E '^#include <(stdint|stddef|string)\.h>' || true)
[ -z "$bad" ] || fail "decoder includes more than stdint.h/stddef.h/string.h: $bad"

"$nm" -u "$out"/*.o | awk 'NF==2 {print $2} NF==1 && !/:$/ {print $1}' | sort -u >"$out/undefined.txt"
"$nm" --defined-only "$out"/*.o | awk 'NF==3 {print $3}' | sort -u >"$out/defined.txt"
extra=$(comm -23 "$out/undefined.txt" "$out/defined.txt" | grep -v -x -E 'memcpy|memset|memcmp' || true)
[ -z "$extra" ] || fail "decoder calls outside itself: $(echo $extra)"

if command -v arm-none-eabi-gcc >/dev/null 2>&1; then
  for src in "$dir"/*.c; do
    arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -mcpu=cortex-m4 -mthumb -O2 -c "$src" \
      -o "$out/arm-$(basename "$src" .c).o" || fail "$src does not build for Cortex-M4"
  done
  echo "check_decoder_portable: Cortex-M4 build OK"
fi
echo "check_decoder_portable: OK (strict C99; libc use: $(comm -23 "$out/undefined.txt" "$out/defined.txt" | tr '\n' ' '))"
