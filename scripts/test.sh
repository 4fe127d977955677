#!/usr/bin/env bash
# Builds and runs every test: host (double), host (float), and the Cortex-M7 image (symbol
# check for allocators + self-test under qemu). Ends with one "N passed, N failed" line.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh || exit 1

passed=0
failed=0
status=0
for preset in host host-float cortex-m7; do
  echo "== ${preset}: configure and build"
  if ! cmake --preset "$preset" > "build-${preset}.log" 2>&1 || \
     ! cmake --build --preset "$preset" >> "build-${preset}.log" 2>&1; then
    tail -50 "build-${preset}.log"
    echo "== ${preset}: BUILD FAILED"
    status=1
    failed=$((failed + 1))
    continue
  fi
  rm -f "build-${preset}.log"
  echo "== ${preset}: test"
  out=$(ctest --preset "$preset" 2>&1)
  rc=$?
  echo "$out" | grep -E "tests passed|Failed|\*\*\*|Not Run|Timeout" || true
  total=$(echo "$out" | sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' | tail -1)
  nfail=$(echo "$out" | sed -n 's/.*, \([0-9]*\) tests failed out of.*/\1/p' | tail -1)
  total=${total:-0}
  nfail=${nfail:-0}
  if [ "$rc" -ne 0 ] && [ "$nfail" -eq 0 ]; then nfail=1; fi
  passed=$((passed + total - nfail))
  failed=$((failed + nfail))
  [ "$rc" -eq 0 ] || status=1
done
echo "${passed} passed, ${failed} failed"
exit $status
