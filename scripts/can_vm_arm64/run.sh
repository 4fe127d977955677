#!/bin/bash
# An emulated arm64 vehicle computer with real CAN controllers: boots Debian's stock arm64
# kernel under qemu-system-aarch64 -M virt (software emulation, one CPU, no network) with two
# Kvaser PCI boards (SJA1000 controllers) on one qemu can-bus, so that frames go through the
# kernel's sja1000/kvaser_pci driver, configured with `ip link set canN type can bitrate ...`
# (not vcan). The initramfs holds busybox, iproute2 and can-utils for arm64 (with their
# libraries), dpkg for arm64, and the arm64 auv-fw package, which the guest installs with
# `dpkg -i` before running guest_check.sh. Exit status: guest_check.sh's.
#
#   scripts/can_vm_arm64/run.sh [--workdir DIR] [--timeout S] [--sim AUV_CAN_SIL [--seconds S]]
#                               [--guest-check SCRIPT] [--add FILE]... DEB
# With --sim (an arm64 auv_can_sil), the guest also runs the closed loop for S mission seconds
# (default 4): the simulator on can1, one installed auv_fw per vehicle on can0, checked against
# the in-process SIL. --guest-check replaces guest_check.sh (e.g. for a measurement); --add
# puts a file into the guest's / .
#   e.g. scripts/can_vm_arm64/run.sh build/deb/auv-fw_0.1.0_arm64.deb
#
# Only Debian packages: the arm64 ones are fetched with apt-get download (needs the arm64
# architecture in apt: scripts/bootstrap.sh adds it) and extracted with dpkg-deb, never
# installed on this machine; qemu-system-arm provides qemu-system-aarch64; glibc comes from the
# cross toolchain's sysroot (libc6-arm64-cross).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
source "$repo/scripts/vm_initramfs.sh"
workdir=${AUV_VM_DIR:-$repo/build/can_vm_arm64}
timeout_s=600
sim=""
seconds=4
check=$here/guest_check.sh
extra=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --sim) sim=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --guest-check) check=$2; shift 2 ;;
    --add) extra+=("$2"); shift 2 ;;
    --workdir) workdir=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    *) break ;;
  esac
done
deb=${1:?usage: $0 [--workdir DIR] [--timeout S] [--sim AUV_CAN_SIL [--seconds S]] AUV_FW_ARM64_DEB}
[[ -f $deb ]] || { echo "error: $deb not found (packaging/build_deb.sh build/linux-arm64 arm64)" >&2; exit 2; }
[[ $(dpkg-deb -f "$deb" Architecture) == arm64 ]] || { echo "error: $deb is not an arm64 package" >&2; exit 2; }
for tool in qemu-system-aarch64 dpkg-deb cpio apt-get modinfo gzip; do
  command -v "$tool" >/dev/null ||
    { echo "error: $tool not found (apt-get install qemu-system-arm cpio kmod)" >&2; exit 2; }
done
sysroot=/usr/aarch64-linux-gnu/lib
[[ -f $sysroot/libc.so.6 ]] || { echo "error: no arm64 glibc in $sysroot (apt-get install g++-aarch64-linux-gnu)" >&2; exit 2; }
mkdir -p "$workdir/debs"

# 1. The arm64 packages: the kernel linux-image-arm64 points to, busybox, iproute2, can-utils,
#    dpkg, and the libraries they link (scripts/vm_initramfs.sh).
vm_kernel arm64 "$workdir/debs"
pkg=$vm_pkg
vmlinuz=$vm_vmlinuz
userland=(busybox-static iproute2 can-utils dpkg libbpf1 libbsd0 libmd0 libcap2 libelf1 zlib1g
          libzstd1 libmnl0 libbz2-1.0 liblzma5 libselinux1 libpcre2-8-0 tar libacl1)
root=$workdir/initramfs
rm -rf "$root"
mkdir -p "$root"/{bin,sbin,proc,sys,dev,tmp,run,lib/modules,var/lib/dpkg/info,var/lib/dpkg/updates,etc}
for p in "${userland[@]}"; do dpkg-deb -x "$(vm_fetch arm64 "$p" "$workdir/debs")" "$root"; done
# busybox-static ships bin/busybox; it is also the /bin/sh that maintainer scripts run with.
[[ -e $root/bin/sh ]] || ln -s busybox "$root/bin/sh"
cp -a "$sysroot"/ld-linux-aarch64.so.1 "$sysroot"/libc.so.6 "$sysroot"/libm.so.6 \
  "$sysroot"/libresolv.so.2 "$root/lib/"
rm -rf "$root/usr/share/doc" "$root/usr/share/man" "$root/usr/share/locale" "$root/usr/lib/aarch64-linux-gnu/tc"

# 2. The CAN modules and their dependencies.
vm_modules "$root" can can-raw can-dev sja1000 kvaser_pci

# 3. The package to install, the check to run, and dpkg's database with libc6 (which the
#    initramfs carries from the cross sysroot) marked installed.
cp "$deb" "$root/auv-fw.deb"
if [[ -n $sim ]]; then
  install -m 0755 "$sim" "$root/auv_can_sil"
  echo "$seconds" >"$root/closed_loop_seconds"
fi
cp "$check" "$root/guest_check.sh"
for f in "${extra[@]}"; do cp "$f" "$root/"; done
# A scenario for the vehicle program's parameter upload, while its command line still takes one.
if [[ -f $repo/sim_host/scenarios/paper.toml ]]; then cp "$repo/sim_host/scenarios/paper.toml" "$root/"; fi
cat >"$root/var/lib/dpkg/status" <<STATUS
Package: libc6
Status: install ok installed
Priority: optional
Section: libs
Maintainer: initramfs
Architecture: arm64
Multi-Arch: same
Version: $(dpkg-query -W -f='${Version}' libc6-arm64-cross 2>/dev/null || echo 2.36-9)
Description: GNU C Library (from the cross toolchain's sysroot)

STATUS
: >"$root/var/lib/dpkg/info/libc6:arm64.list"
: >"$root/var/lib/dpkg/available"
echo arm64 >"$root/var/lib/dpkg/arch"
# dpkg insists that these exist; nothing in the package needs them.
for stub in ldconfig start-stop-daemon; do printf '#!/bin/sh\nexit 0\n' >"$root/sbin/$stub"; chmod +x "$root/sbin/$stub"; done

cat >"$root/init" <<'INIT'
#!/bin/busybox sh
# busybox's applets last on PATH: iproute2's ip (CAN bit timing) and dpkg's tools go first.
mkdir -p /busybox
/bin/busybox --install -s /busybox
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:/busybox
export LD_LIBRARY_PATH=/lib/aarch64-linux-gnu:/usr/lib/aarch64-linux-gnu:/lib
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
for m in $(cat /modules.order); do
  insmod /lib/modules/$m || echo "can_vm_arm64: insmod $m failed"
done
ip link set lo up
sh /guest_check.sh
rc=$?
echo "CAN_VM_EXIT=$rc"
sync
poweroff -f
INIT
chmod +x "$root/init"
vm_pack "$root" "$workdir/initramfs.gz"

# 4. Boot: two Kvaser PCI boards (one SJA1000 channel each) on one emulated CAN bus.
log=$workdir/console.log
start=$(date +%s)
timeout "$timeout_s" qemu-system-aarch64 -M virt -cpu cortex-a57 -m 768 -smp 1 -nographic \
  -no-reboot -nic none -kernel "$vmlinuz" -initrd "$workdir/initramfs.gz" \
  -append "console=ttyAMA0 quiet loglevel=3 panic=-1" \
  -object can-bus,id=canbus0 \
  -device kvaser_pci,canbus=canbus0 -device kvaser_pci,canbus=canbus0 \
  </dev/null 2>&1 | tee "$log" || true
echo "can_vm_arm64: $(($(date +%s) - start)) s from boot to power-off ($pkg)"
rc=$(vm_exit_status "$log" CAN_VM_EXIT)
[[ -n $rc ]] || { echo "error: the VM did not report an exit status (see $log)" >&2; exit 98; }
exit "$rc"
