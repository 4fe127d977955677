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
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "bootstrap: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
