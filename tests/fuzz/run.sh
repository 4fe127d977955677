#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for a fixed time and prints one summary line each:
#   fuzz <target>: <runs> runs in <s> s, <n> findings
# Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS_PER_TARGET] [TARGET...]
# The seed corpus (tests/fuzz/corpus/<target>/) is copied to BUILD_DIR/fuzz_corpus/<target>/,
# which the run extends; crash inputs go to BUILD_DIR/fuzz_findings/<target>/. Exit status 1
# if any target found something (or failed to run).
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:?usage: run.sh BUILD_DIR [SECONDS] [TARGET...]}"
secs="${2:-20}"
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(decoder reassembly vehicle_app vehicle_app_mpc candump scenario vehicle_config mission)
status=0
for t in "${targets[@]}"; do
  exe="${build}/tests/fuzz/fuzz_${t}"
  corpus="${build}/fuzz_corpus/${t}"
  findings="${build}/fuzz_findings/${t}"
  mkdir -p "$corpus" "$findings"
  cp -n "${here}/corpus/${t}/"* "$corpus/" 2>/dev/null || true
  log="${build}/fuzz_${t}.log"
  if [ ! -x "$exe" ]; then
    echo "fuzz ${t}: NOT BUILT (${exe})"
    status=1
    continue
  fi
  "$exe" -max_total_time="$secs" -print_final_stats=1 -artifact_prefix="${findings}/" \
    "$corpus" > "$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9]*\).*/\1/p' "$log" | tail -1)
  took=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
  n=$(find "$findings" -type f | wc -l)
  echo "fuzz ${t}: ${runs:-?} runs in ${took:-$secs} s, ${n} findings"
  if [ "$rc" -ne 0 ] || [ "$n" -ne 0 ]; then
    grep -E "oracle|ERROR|SUMMARY|runtime error" "$log" | head -5
    echo "  (log: ${log}; inputs: ${findings}/)"
    status=1
  fi
done
exit $status
