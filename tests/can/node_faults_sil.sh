#!/bin/bash
# Node faults in the multi-process SIL over CAN (the simulator and one auv_fw process per
# vehicle on the userspace bus):
#  1. the scenario's node faults: vehicle 2 killed at 4 s and restarted at 8 s, vehicle 3
#     stopped for 0.5 s (within the watchdog grace: continued), vehicle 4 stopped at 12 s for
#     3 s (beyond grace 1 s: killed at 13 s, restarted at 15 s). The run must end normally,
#     mission time reaching the end, equal bit for bit to the in-process CAN SIL (which
#     emulates the faults), the listeners must drop each dead vehicle and take it back;
#  2. a firmware stopped from outside (SIGSTOP, no fault in the scenario) must be found
#     within --step-timeout, SIGKILLed, and the run must still reach the end (exit 4: a
#     firmware died outside the scenario's faults).
#   node_faults_sil.sh BUILD_DIR SOURCE_DIR HUB_NAME
set -euo pipefail
build=$1; src=$2; bus="$3_$$"
sil="$build/sim_host/can_sil/auv_can_sil"
fw="$build/firmware/linux/auv_fw"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cp "$src/sim_host/scenarios/paper.toml" "$dir/nodes.toml"
cat >>"$dir/nodes.toml" <<'TOML'

[[faults]]
kind = "node_kill"
vehicle = 2
start = 4
end = 8

[[faults]]
kind = "node_stop"
vehicle = 3
start = 10
end = 10.5

[[faults]]
kind = "node_stop"
vehicle = 4
start = 12
end = 15
grace = 1.0
TOML
fail() { cat "$dir/out"; echo "FAIL: $1"; exit 1; }
rc=0
"$sil" -s "$dir/nodes.toml" --scheme hierarchical_dlmpc --duration 20 --bus "hub:$bus" \
  --start-hub --spawn-firmware "$fw" --step-timeout 10 --check-equivalence >"$dir/out" 2>&1 ||
  rc=$?
[[ $rc == 0 ]] || fail "auv_can_sil exited with $rc"
cat "$dir/out"
grep -q 'equivalence: identical to the in-process CAN SIL bit for bit (201 steps' "$dir/out" ||
  fail "not identical to the in-process CAN SIL"
grep -q 't = 4.00 s: vehicle 2: firmware killed' "$dir/out" || fail "vehicle 2 not killed"
grep -q 't = 8.00 s: vehicle 2: firmware restarted' "$dir/out" || fail "vehicle 2 not restarted"
grep -q 't = 10.50 s: vehicle 3: firmware continued' "$dir/out" || fail "vehicle 3 not continued"
grep -q 't = 13.00 s: vehicle 4: stopped longer than node_stop.grace: killed by the watchdog' \
  "$dir/out" || fail "vehicle 4 not killed after the grace"
grep -q 't = 15.00 s: vehicle 4: firmware restarted' "$dir/out" || fail "vehicle 4 not restarted"
grep -q 'node events: stops 2, continues 1, kills 1, watchdog kills 1, restarts 2, found dead 0' \
  "$dir/out" || fail "node event counts"
# Vehicle 3 listens to vehicle 2 only, vehicle 1 to vehicle 4 (paper adjacency): each drops
# its neighbour neighbour_timeout (0.5 s) after its last broadcast and takes it back.
grep -qE '^  vehicle 3: neighbours_lost 0x1 at 4\.50 s, 0x0 at 8\.[0-9]+ s$' "$dir/out" ||
  fail "vehicle 3 did not drop and take back vehicle 2"
grep -qE '^  vehicle 1: neighbours_lost 0x1 at 12\.[0-9]+ s, 0x0 at 1[5-6]\.[0-9]+ s$' "$dir/out" ||
  fail "vehicle 1 did not drop and take back vehicle 4"
for v in 1 2 3 4; do
  grep -qE "^  vehicle $v: mode run," "$dir/out" || fail "vehicle $v not in run at the end"
done

# 2. SIGSTOP from outside: the simulator must find it and go on.
rc=0
"$sil" -s "$src/sim_host/scenarios/paper.toml" --scheme hierarchical_dlmpc --duration 40 \
  --bus "hub:${bus}_b" --start-hub --spawn-firmware "$fw" --step-timeout 1 >"$dir/out" 2>&1 &
sim=$!
victim=""
for _ in $(seq 200); do
  victim=$(pgrep -P "$sim" -f 'vehicle2\.toml' || true)
  [[ -n $victim ]] && break
  sleep 0.05
done
[[ -n $victim ]] || { kill "$sim"; fail "no firmware process of vehicle 2 seen"; }
sleep 0.7  # well into the run (40 s of mission time take seconds of wall time)
kill -STOP "$victim"
wait "$sim" || rc=$?
cat "$dir/out"
[[ $rc == 4 ]] || fail "expected exit 4 (a firmware died outside the faults), got $rc"
grep -qE 'vehicle 2: no force command within --step-timeout 1 s: killed; the run goes on' \
  "$dir/out" || fail "the stopped firmware was not found and killed"
grep -q "4 vehicles, 40 s, over CAN" "$dir/out" || fail "the run did not reach its end"
grep -q 'found dead 1' "$dir/out" || fail "death not counted"
grep -qE '^  vehicle 3: neighbours_lost 0x1 at [0-9.]+ s$' "$dir/out" ||
  fail "vehicle 3 did not drop the dead vehicle 2"
kill -0 "$victim" 2>/dev/null && fail "the stopped firmware (pid $victim) is still there"
echo "PASS"
