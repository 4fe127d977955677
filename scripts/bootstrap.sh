#!/usr/bin/env bash
# Installs every Debian package the project needs that is missing, with --no-install-recommends.
# Idempotent: when everything is present it does nothing (no apt-get update, no network).
set -euo pipefail

PACKAGES=(
  # toolchain and build (clang + libclang-rt-14-dev: the libFuzzer targets, tests/fuzz)
  g++ make cmake pkg-config git clang libclang-rt-14-dev
  # libraries (Eigen fixed-size only, tests, benchmarks, scenario files, CLI, IPOPT for tests)
  libeigen3-dev catch2 libbenchmark-dev libtomlplusplus-dev libcli11-dev coinor-libipopt-dev
  # vehicle target: Cortex-M7 cross compiler, newlib, and the emulator for the self-test
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  # CAN tools, and the VM that gives CI a kernel with vcan
  can-utils qemu-system-x86 busybox-static cpio kmod
  # figures
  python3 python3-matplotlib python3-numpy
  # arm64 vehicle computer: cross compiler, user-mode emulation for its tests, package checks
  # (qemu-system-arm also provides qemu-system-aarch64 for the emulated vehicle computer)
  g++-aarch64-linux-gnu qemu-user lintian
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
# The emulated arm64 vehicle computer (scripts/can_vm_arm64) fetches arm64 packages with
# apt-get download (nothing arm64 is installed here): apt must know the architecture.
need_update=0
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "bootstrap: adding the arm64 architecture to apt (for apt-get download)" >&2
  $SUDO dpkg --add-architecture arm64
  need_update=1
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  if [ "$need_update" -eq 1 ]; then $SUDO apt-get update -qq; fi
  exit 0
fi

echo "bootstrap: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
