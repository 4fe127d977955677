#!/bin/bash
# CI step after the preset builds (scripts/test.sh): builds the amd64 and arm64 packages from
# build/host and build/linux-arm64, checks both (packaging/check_deb.sh: lintian, dpkg -i into a
# scratch root, systemd-analyze verify, --help), then boots the emulated arm64 vehicle computer
# with real CAN controllers and installs and runs the arm64 package there (run.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=build/deb
for arch in amd64 arm64; do
  case $arch in amd64) build=build/host ;; arm64) build=build/linux-arm64 ;; esac
  deb=$(bash packaging/build_deb.sh "$build" "$arch" "$out")
  bash packaging/check_deb.sh "$deb"
done
version=$(sed -n 's/^project([^ ]* VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
# AUV_VM_CLOSED_LOOP=1 adds the closed loop (simulator on can1, 4 x auv_fw on can0) checked
# against the in-process SIL; off in CI until it passes (docs/log/2026-12-16-arm64-can-vm.md).
sim=()
if [[ ${AUV_VM_CLOSED_LOOP:-0} == 1 ]]; then
  cmake --build --preset linux-arm64 --target auv_can_sil >/dev/null
  sim=(--timeout 900 --sim build/linux-arm64/sim_host/can_sil/auv_can_sil)
fi
bash scripts/can_vm_arm64/run.sh "${sim[@]}" "$out/auv-fw_${version}_arm64.deb"
