#!/bin/bash
# Multi-process SIL over CAN: the simulator and one auv_fw process per vehicle on one
# bus, lockstep, checked bit for bit against the in-process run_sil(). A malformed frame
# (classic, no data: no tail byte) addressed to vehicle 2's navigation id is put on the bus at
# t = 1 s; vehicle 2's firmware must count it as malformed and the run must still be identical.
#   multiprocess_sil.sh BUILD_DIR SOURCE_DIR BUS [extra auv_can_sil args]
#   BUS: hub:NAME (userspace bus, started here) or socketcan:vcan0
set -euo pipefail
build=$1; src=$2; bus=$3; shift 3
hub=()
# Hub names are abstract UNIX addresses, global on the host: make ours unique per run.
[[ $bus == hub:* ]] && { hub=(--start-hub); bus="${bus}_$$"; }
out=$(mktemp)
trap 'rm -f "$out" "$out.log"' EXIT
"$build/sim_host/can_sil/auv_can_sil" -s "$src/sim_host/scenarios/paper.toml" --duration 20 \
  --bus "$bus" "${hub[@]}" --spawn-firmware "$build/firmware/linux/auv_fw" \
  --inject '1.0@101#' --check-equivalence --log "$out.log" "$@" >"$out" 2>&1 || {
  cat "$out"; echo "FAIL: auv_can_sil exited with $?"; exit 1; }
cat "$out"
grep -q 'equivalence: identical' "$out" || { echo "FAIL: not identical"; exit 1; }
grep -q 'auv_fw vehicle 2: .* dropped: malformed=1 ' "$out" ||
  { echo "FAIL: vehicle 2 did not count the malformed frame"; exit 1; }
grep -q 'auv_fw vehicle 1: .* dropped: malformed=0 ' "$out" ||
  { echo "FAIL: vehicle 1 should not see vehicle 2's navigation frames"; exit 1; }
# The log is candump -l: our force commands (0x120 + vehicle) are in it.
grep -qE '^\([0-9]+\.[0-9]{6}\) [a-z0-9]+ 121#' "$out.log" || { echo "FAIL: log lacks force frames"; exit 1; }
echo "PASS"
