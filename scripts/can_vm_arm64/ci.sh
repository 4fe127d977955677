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
bash scripts/can_vm_arm64/run.sh "$out/auv-fw_$(sed -n 's/^project([^ ]* VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)_arm64.deb"
