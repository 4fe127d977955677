#!/bin/bash
# CI step after the preset builds (scripts/test.sh): builds the amd64 and arm64 packages from
# build/host and build/linux-arm64, checks both (packaging/check_deb.sh: lintian, dpkg -i into a
# scratch root, systemd-analyze verify, --help), then boots the emulated arm64 vehicle computer
# with real CAN controllers, installs and runs the arm64 package there and closes the loop
# with the simulator over the real drivers (run.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=build/deb
for arch in amd64 arm64; do
  case $arch in amd64) build=build/host ;; arm64) build=build/linux-arm64 ;; esac
  deb=$(bash packaging/build_deb.sh "$build" "$arch" "$out")
  bash packaging/check_deb.sh "$deb"
done
version=$(sed -n 's/^project([^ ]* VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
# The closed loop (simulator on can1, 4 x auv_fw on can0, checked against the in-process SIL)
# for AUV_VM_SECONDS of mission (default 10: 101 control steps, about 50 s of the VM's time);
# AUV_VM_CLOSED_LOOP=0 leaves it out.
sim=()
if [[ ${AUV_VM_CLOSED_LOOP:-1} == 1 ]]; then
  cmake --build --preset linux-arm64 --target auv_can_sil >/dev/null
  sim=(--sim build/linux-arm64/sim_host/can_sil/auv_can_sil --seconds "${AUV_VM_SECONDS:-10}")
fi
bash scripts/can_vm_arm64/run.sh "${sim[@]}" "$out/auv-fw_${version}_arm64.deb"
