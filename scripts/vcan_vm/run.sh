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

# 1. The kernel package: the version linux-image-amd64 points to.
kernel_pkg() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}'; }
pkg=$(kernel_pkg)
if [[ -z $pkg ]] && ! ls "$workdir"/linux-image-*-amd64_*.deb >/dev/null 2>&1; then
  # A fresh machine may have no apt lists yet: fetch them once (root, as in CI).
  apt-get update -qq >/dev/null 2>&1 || true
  pkg=$(kernel_pkg)
fi
if [[ -z $pkg ]]; then  # no apt lists (apt-get update not run): use a cached package
  cached=$(ls "$workdir"/linux-image-*-amd64_*.deb 2>/dev/null | head -1 || true)
  [[ -n $cached ]] && pkg=$(basename "$cached" | sed 's/_.*//')
fi
[[ -n $pkg ]] || { echo "error: apt-cache knows no linux-image-amd64 dependency (run apt-get update)" >&2; exit 2; }
kver=${pkg#linux-image-}
kdir=$workdir/$pkg
if [[ ! -f $kdir/.extracted ]]; then
  deb=$(ls "$workdir"/"${pkg}"_*.deb 2>/dev/null | head -1 || true)
  if [[ -z $deb ]]; then
    (cd "$workdir" && apt-get download "$pkg" >/dev/null 2>&1) ||
      { echo "error: apt-get download $pkg failed" >&2; exit 2; }
    deb=$(ls "$workdir"/"${pkg}"_*.deb | head -1)
  fi
  rm -rf "$kdir"
  dpkg-deb -x "$deb" "$kdir"
  touch "$kdir/.extracted"
fi
vmlinuz=$kdir/boot/vmlinuz-$kver
moddir=$kdir/lib/modules/$kver
[[ -f $vmlinuz && -d $moddir ]] || { echo "error: $pkg has no vmlinuz/modules" >&2; exit 2; }

# 2. Modules and their dependencies (modinfo, since the package ships no modules.dep),
#    dependencies first. Compressed modules (.ko.xz / .ko.zst / .ko.gz) are unpacked here,
#    so busybox insmod only ever sees plain .ko files.
declare -A seen=()
order=()
find_module() { find "$moddir/kernel" -name "$1.ko" -o -name "$1.ko.xz" -o -name "$1.ko.zst" -o -name "$1.ko.gz" | head -1; }
add_module() {
  local name=$1 path deps d
  [[ -n ${seen[$name]:-} ]] && return
  seen[$name]=1
  path=$(find_module "$name")
  [[ -n $path ]] || { echo "error: module $name not in $pkg" >&2; exit 2; }
  deps=$(modinfo -F depends "$path" | tr ',' ' ')
  for d in $deps; do add_module "$d"; done
  order+=("$path")
}
for m in virtio_pci 9pnet_virtio 9p can can-raw can-dev vcan; do add_module "$m"; done

root=$workdir/initramfs
rm -rf "$root"
mkdir -p "$root"/{bin,proc,sys,dev,host,lib/modules,tmp}
cp "$busybox_bin" "$root/bin/busybox"
: >"$root/modules.order"
for path in "${order[@]}"; do
  base=$(basename "$path")
  case $base in
    *.ko.xz) xz -dc "$path" >"$root/lib/modules/${base%.xz}"; base=${base%.xz} ;;
    *.ko.zst) zstd -qdc "$path" >"$root/lib/modules/${base%.zst}"; base=${base%.zst} ;;
    *.ko.gz) gzip -dc "$path" >"$root/lib/modules/${base%.gz}"; base=${base%.gz} ;;
    *) cp "$path" "$root/lib/modules/$base" ;;
  esac
  echo "$base" >>"$root/modules.order"
done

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
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) >"$workdir/initramfs.gz"

# 4. Boot. No KVM (software emulation), one CPU, no network.
log=$workdir/console.log
start=$(date +%s)
timeout "$timeout_s" qemu-system-x86_64 -nographic -no-reboot -m 512 -nic none -smp 1 \
  -kernel "$vmlinuz" -initrd "$workdir/initramfs.gz" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1" \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  </dev/null 2>&1 | tee "$log" || true
echo "vcan_vm: $(($(date +%s) - start)) s from boot to power-off"
rc=$(tr -d '\r' <"$log" | sed -n 's/^VCAN_VM_EXIT=\([0-9]*\).*/\1/p' | tail -1)
[[ -n $rc ]] || { echo "error: the VM did not report an exit status (see $log)" >&2; exit 98; }
exit "$rc"
