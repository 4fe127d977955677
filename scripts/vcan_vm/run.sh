#!/bin/bash
# Real SocketCAN on a machine whose kernel has no CAN: boots Debian's stock kernel under qemu
# (software emulation, one CPU, no network, no KVM needed), with a busybox initramfs that
# loads can, can-raw, can-dev, vcan (+ virtio/9p), creates vcan0 (CAN FD MTU 72), mounts the
# host's / read-only over 9p, chroots into it and runs COMMAND in the current directory,
# with a tmpfs on /tmp (on /var/tmp if the caller's directory is under /tmp). The exit status
# is COMMAND's.
#
#   scripts/vcan_vm/run.sh [--workdir DIR] [--timeout S] -- COMMAND [ARGS...]
#   e.g. scripts/vcan_vm/run.sh -- bash scripts/vcan_vm/guest_check.sh build
#
# Only Debian packages are used: linux-image-<version>-amd64 (fetched with apt-get download,
# extracted with dpkg-deb, never installed), busybox-static, cpio, qemu-system-x86.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
source "$repo/scripts/vm_initramfs.sh"
workdir=${AUV_VM_DIR:-$repo/build/vcan_vm}
timeout_s=900
while [[ $# -gt 0 ]]; do
  case $1 in
    --workdir) workdir=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[[ $# -gt 0 ]] || { echo "usage: $0 [--workdir DIR] [--timeout S] -- COMMAND..." >&2; exit 2; }
for tool in qemu-system-x86_64 dpkg-deb cpio busybox apt-get modinfo; do
  command -v "$tool" >/dev/null ||
    { echo "error: $tool not found (apt-get install qemu-system-x86 busybox-static cpio kmod)" >&2; exit 2; }
done
busybox_bin=$(command -v busybox)
if command -v file >/dev/null; then
  file -L "$busybox_bin" | grep -q 'statically linked' ||
    { echo "error: $busybox_bin is not static (install busybox-static)" >&2; exit 2; }
fi
mkdir -p "$workdir"

# 1. The kernel linux-image-amd64 points to, and 2. the modules with their dependencies
#    (scripts/vm_initramfs.sh).
vm_kernel amd64 "$workdir"
vmlinuz=$vm_vmlinuz
root=$workdir/initramfs
rm -rf "$root"
mkdir -p "$root"/{bin,proc,sys,dev,host,lib/modules,tmp}
cp "$busybox_bin" "$root/bin/busybox"
vm_modules "$root" virtio_pci 9pnet_virtio 9p can can-raw can-dev vcan

# 3. The command, run in the chroot from the caller's directory. The guest's writable scratch
#    space is a tmpfs on /tmp, unless the caller's directory (e.g. a CI clone) lives under /tmp:
#    then the tmpfs goes on /var/tmp so that it does not hide the checkout.
scratch=/tmp
case $PWD/ in /tmp/*) scratch=/var/tmp ;; esac
echo "$scratch" >"$root/scratch"
{
  echo "cd $(printf '%q' "$PWD") || exit 97"
  printf '%q ' "$@"
  echo
} >"$root/cmd.sh"

cat >"$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in $(cat /modules.order); do
  insmod /lib/modules/$m || echo "vcan_vm: insmod $m failed"
done
ip link set lo up
ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 && ip link set vcan0 up ||
  echo "vcan_vm: cannot create vcan0"
rc=99
if mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=262144 hostroot /host; then
  mount -t proc proc /host/proc
  mount -t sysfs sys /host/sys
  mount -t devtmpfs dev /host/dev
  scratch=$(cat /scratch)
  mount -t tmpfs tmp "/host$scratch"
  cp /cmd.sh "/host$scratch/.vcan_vm_cmd.sh"
  echo "vcan_vm: vcan0 up ($(cat /sys/class/net/vcan0/mtu 2>/dev/null) bytes MTU), running the command"
  chroot /host /usr/bin/env -i PATH=/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin HOME="$scratch" \
    TMPDIR="$scratch" /bin/sh "$scratch/.vcan_vm_cmd.sh"
  rc=$?
else
  echo "vcan_vm: cannot mount the host root over 9p"
fi
echo "VCAN_VM_EXIT=$rc"
sync
poweroff -f
INIT
chmod +x "$root/init"
vm_pack "$root" "$workdir/initramfs.gz"

# 4. Boot. No KVM (software emulation), one CPU, no network.
log=$workdir/console.log
start=$(date +%s)
timeout "$timeout_s" qemu-system-x86_64 -nographic -no-reboot -m 512 -nic none -smp 1 \
  -kernel "$vmlinuz" -initrd "$workdir/initramfs.gz" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1" \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  </dev/null 2>&1 | tee "$log" || true
echo "vcan_vm: $(($(date +%s) - start)) s from boot to power-off"
rc=$(vm_exit_status "$log" VCAN_VM_EXIT)
[[ -n $rc ]] || { echo "error: the VM did not report an exit status (see $log)" >&2; exit 98; }
exit "$rc"
