#!/bin/bash
# A mission uploaded over CAN between processes: the simulator and one auv_fw process per
# vehicle on one bus, the scenario's route and its diamond-to-line change sent as MissionUpload
# parts before the first step and acknowledged by every vehicle (MissionAck), the closed loop
# checked bit for bit against the in-process run_sil() (which gets the mission by upload too).
#   mission_sil.sh BUILD_DIR SOURCE_DIR BUS [extra auv_can_sil args]
#   BUS: hub:NAME (userspace bus, started here) or socketcan:vcan0
set -euo pipefail
build=$1; src=$2; bus=$3; shift 3
hub=()
[[ $bus == hub:* ]] && { hub=(--start-hub); bus="${bus}_$$"; }
out=$(mktemp)
trap 'rm -f "$out" "$out.log"' EXIT
# 190 s: the formation change starts at 180 s.
"$build/sim_host/can_sil/auv_can_sil" -s "$src/sim_host/scenarios/waypoint_diamond_to_line.toml" \
  --duration 190 --bus "$bus" "${hub[@]}" --spawn-firmware "$build/firmware/linux/auv_fw" \
  --check-equivalence --log "$out.log" "$@" >"$out" 2>&1 || {
  cat "$out"; echo "FAIL: auv_can_sil exited with $?"; exit 1; }
cat "$out"
grep -q 'equivalence: identical' "$out" || { echo "FAIL: not identical"; exit 1; }
# The upload (0x01C) and every vehicle's answer (0x150 + vehicle) are on the bus.
grep -qE '^\([0-9]+\.[0-9]{6}\) [a-z0-9]+ 01C#' "$out.log" || { echo "FAIL: no MissionUpload"; exit 1; }
for v in 0 1 2 3; do
  grep -qE "^\([0-9]+\.[0-9]{6}\) [a-z0-9]+ 15$v#" "$out.log" ||
    { echo "FAIL: no MissionAck from vehicle $((v + 1))"; exit 1; }
done
echo "PASS"
