#!/bin/sh
# expect_failure.sh PATTERN CMD [ARGS...]: passes when CMD exits non-zero and
# its combined output matches PATTERN (grep -E): an error must be clear, not
# just present.
pattern=$1
shift
out=$("$@" 2>&1)
rc=$?
echo "$out"
if [ "$rc" -eq 0 ]; then
  echo "expected a non-zero exit, got 0"
  exit 1
fi
echo "$out" | grep -Eq "$pattern" || { echo "output does not match: $pattern"; exit 1; }
exit 0
