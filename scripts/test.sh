#!/usr/bin/env bash
# Builds and runs every test: host (double, including the IPOPT cross-check of the solver),
# host (float), the Cortex-M7 images in double and float (symbol check for allocators, the
# vehicle program replaying the paper scenario under qemu with the instruction-count plugin:
# per-step table, memory and stack report, budgets; tests/target/step_report.py), and
# the multi-process SIL over real SocketCAN (vcan0) inside a qemu VM booting Debian's stock
# kernel (this machine's kernel has no CAN; scripts/vcan_vm/); the arm64 cross build (core
# tests under qemu-aarch64), the amd64/arm64 .deb checks and the emulated arm64 vehicle
# computer with real CAN drivers (scripts/can_vm_arm64/); the unit tests again under
# ASan + UBSan (host-asan: the core, protocol, app, HAL, configuration and solver-part tests;
# the long closed-loop SIL tests run in the optimised presets), and every libFuzzer target for AUV_FUZZ_SECONDS (default 20) each
# (host-fuzz, tests/fuzz/run.sh). Ends with one "N passed, N failed" line. AUV_SKIP_VM=1 skips
# the VMs (e.g. where qemu cannot run).
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh || exit 1

passed=0
failed=0
status=0
# Each stage's wall time, printed as it ends, to keep the whole run within CI's budget.
stage_start=$SECONDS
took() { echo "   (${1}: $((SECONDS - stage_start)) s)"; stage_start=$SECONDS; }
for preset in host host-float cortex-m7 cortex-m7-float linux-arm64 host-asan; do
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
  took "${preset} build"
  echo "== ${preset}: test"
  out=$(ctest --preset "$preset" -j2 2>&1)
  rc=$?
  echo "$out" | grep -E "tests passed|Failed|\*\*\*|Not Run|Timeout" || true
  case "$preset" in cortex-m7*)  # the per-step table and memory report of the target tests
    sed -n '/^Instructions per control step/,/^step_report: /p' \
      "build/${preset}/Testing/Temporary/LastTest.log" 2>/dev/null || true ;;
  esac
  total=$(echo "$out" | sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' | tail -1)
  nfail=$(echo "$out" | sed -n 's/.*, \([0-9]*\) tests failed out of.*/\1/p' | tail -1)
  total=${total:-0}
  nfail=${nfail:-0}
  if [ "$rc" -ne 0 ] && [ "$nfail" -eq 0 ]; then nfail=1; fi
  passed=$((passed + total - nfail))
  failed=$((failed + nfail))
  [ "$rc" -eq 0 ] || status=1
  took "${preset} test"
done
if [ "${AUV_SKIP_VM:-0}" != "1" ]; then
  echo "== vcan0 in a VM: multi-process SIL over SocketCAN + can-utils checks"
  if bash scripts/vcan_vm/run.sh -- bash scripts/vcan_vm/guest_check.sh build/host > build-vm.log 2>&1; then
    grep -E "^equivalence|VCAN CHECK|vcan_vm:" build-vm.log || true
    rm -f build-vm.log
    passed=$((passed + 1))
  else
    tail -40 build-vm.log
    echo "== vcan0 VM check FAILED"
    failed=$((failed + 1))
    status=1
  fi
  took "vcan VM"
fi
if [ "${AUV_SKIP_VM:-0}" != "1" ]; then
  echo "== packages (amd64, arm64) and the emulated arm64 vehicle computer (real CAN driver)"
  if bash scripts/can_vm_arm64/ci.sh > build-arm64-vm.log 2>&1; then
    grep -E "^check_deb|^can_vm_arm64:|CAN VM CHECK" build-arm64-vm.log || true
    rm -f build-arm64-vm.log
    passed=$((passed + 1))
  else
    tail -40 build-arm64-vm.log
    echo "== packages / arm64 vehicle computer FAILED"
    failed=$((failed + 1))
    status=1
  fi
  took "packages and arm64 VM"
fi
echo "== host-fuzz: libFuzzer targets, ${AUV_FUZZ_SECONDS:-20} s each"
if cmake --preset host-fuzz > build-host-fuzz.log 2>&1 && \
   cmake --build --preset host-fuzz >> build-host-fuzz.log 2>&1; then
  rm -f build-host-fuzz.log
  fuzz_out=$(bash tests/fuzz/run.sh build/host-fuzz "${AUV_FUZZ_SECONDS:-20}")
  [ $? -eq 0 ] || status=1
  echo "$fuzz_out"
  passed=$((passed + $(echo "$fuzz_out" | grep -c "^fuzz .*, 0 findings$")))
  failed=$((failed + $(echo "$fuzz_out" | grep "^fuzz " | grep -vc ", 0 findings$")))
else
  tail -50 build-host-fuzz.log
  echo "== host-fuzz: BUILD FAILED"
  status=1
  failed=$((failed + 1))
fi
took "host-fuzz"
echo "${passed} passed, ${failed} failed (${SECONDS} s)"
exit $status
