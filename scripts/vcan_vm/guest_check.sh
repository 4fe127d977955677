#!/bin/bash
# Runs inside the VM of run.sh (real SocketCAN on vcan0), from the repository root:
#   scripts/vcan_vm/run.sh -- bash scripts/vcan_vm/guest_check.sh build
# 1. candump -l records the bus while
# 2. the multi-process SIL (simulator + 4 auv_fw processes, lockstep, CAN FD) runs on vcan0 and
#    must equal the in-process run_sil() bit for bit; an injected malformed frame is counted;
# 3. cansend (can-utils) puts malformed frames on vcan0: auv_fw counts and drops them;
# 4. candump's log holds our frames and replays into auv_fw (our parser reads can-utils' log);
# 5. with vcan0 down, auv_fw refuses to start: exit 3 and the command that brings it up.
set -euo pipefail
build=${1:-build}
src=$(pwd)
fw=$build/firmware/linux/auv_fw
scenario=$src/sim_host/scenarios/paper.toml
work=$(mktemp -d)
ip -details link show vcan0 | head -1

(cd "$work" && exec candump -l vcan0) &
candump_pid=$!
sleep 0.5

echo "== HAL bus contract on SocketCAN vcan0 (FD + classic, order, kernel filters, stamps, stats)"
"$build/tests/test_hal" -w NoTests "[socketcan]"
echo "== HAL SocketCAN backend particulars (SO_RXQ_OVFL drop count)"
"$build/tests/test_hal" -w NoTests "SocketCAN backend*"

echo "== multi-process SIL on vcan0 (CAN FD)"
t0=$SECONDS
bash "$src/tests/can/multiprocess_sil.sh" "$build" "$src" socketcan:vcan0
echo "   took $((SECONDS - t0)) s in the VM"

echo "== cansend of malformed frames to vehicle 2's navigation id (0x101)"
# The vehicle files the simulator writes from the scenario (auv_fw --config, as on a vehicle).
"$build/sim_host/can_sil/auv_can_sil" -s "$scenario" --bus socketcan:vcan0 -q \
  --write-vehicle-files "$work"
"$fw" --config "$work/vehicle2.toml" --lockstep --idle-exit 2 2>"$work/fw.txt" &
fw_pid=$!
sleep 1
cansend vcan0 '101#'                  # classic, no data: no tail byte
cansend vcan0 '101##0'                # CAN FD, no data
cansend vcan0 '101#C0'                # tail byte with start+end but toggle 0: invalid start
wait "$fw_pid" || true                # exits after 2 s without frames (status 1 by design)
cat "$work/fw.txt"
grep -q 'dropped: malformed=3 ' "$work/fw.txt" ||
  { echo "FAIL: auv_fw did not count the 3 malformed frames"; exit 1; }

kill "$candump_pid"
wait "$candump_pid" 2>/dev/null || true
log=$(ls "$work"/candump-*.log | head -1)
echo "== candump -l log $log: $(wc -l <"$log") frames"
grep -q ' vcan0 121##' "$log" || { echo "FAIL: candump saw no force command of vehicle 2"; exit 1; }
grep -q ' vcan0 201##' "$log" || { echo "FAIL: candump saw no trajectory of vehicle 2"; exit 1; }
grep -q ' vcan0 101#$' "$log" || { echo "FAIL: candump did not see the cansend frame"; exit 1; }
# The SIL run's frames replay into a firmware process: vehicle 1 steps 201 times again.
"$fw" --config "$work/vehicle1.toml" --replay "$log" 2>"$work/replay.txt"
cat "$work/replay.txt"
grep -q 'steps=201 ' "$work/replay.txt" || { echo "FAIL: replay did not step 201 times"; exit 1; }

echo "== a CAN interface that is down: auv_fw refuses to start (exit 3, the command that fixes it)"
ip link set vcan0 down
rc=0
"$fw" --config "$work/vehicle1.toml" --lockstep --idle-exit 2 2>"$work/down.txt" || rc=$?
ip link set vcan0 up
cat "$work/down.txt"
[ "$rc" -eq 3 ] && grep -q "can.interface: 'vcan0' is down (bring it up first: ip link set vcan0 up" \
  "$work/down.txt" && ! grep -q 'auv_fw vehicle 1: mode=' "$work/down.txt" ||
  { echo "FAIL: auv_fw on a down vcan0: exit $rc"; exit 1; }
rm -rf "$work"
echo "VCAN CHECK PASS"
