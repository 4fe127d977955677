# Shared by the qemu VMs (scripts/vcan_vm/run.sh, scripts/can_vm_arm64/run.sh); sourced, not run.
# Builds the pieces of a busybox initramfs around one of Debian's stock kernels:
#   vm_kernel ARCH DEBDIR           the kernel linux-image-ARCH depends on, fetched with
#                                   apt-get download into DEBDIR (cached there) and extracted;
#                                   sets vm_pkg, vm_kver, vm_vmlinuz, vm_moddir
#   vm_fetch ARCH PKG DEBDIR        apt-get download PKG:ARCH into DEBDIR once; prints the .deb
#   vm_modules ROOT MODULE...       the modules and their dependencies (modinfo, dependencies
#                                   first) into ROOT/lib/modules, uncompressed for busybox
#                                   insmod, their load order in ROOT/modules.order
#   vm_pack ROOT OUT                ROOT as a gzip'd newc cpio archive
#   vm_exit_status LOG TAG          the status the guest printed as TAG=N on the console
# The guest's /init loads the modules with: for m in $(cat /modules.order); do insmod ...
# Only Debian packages: extracted with dpkg-deb, never installed on this machine.

vm_fetch() {
  local arch=$1 p=$2 dir=$3 deb
  deb=$(ls "$dir/${p}"_*_"$arch".deb 2>/dev/null | head -1 || true)
  if [[ -z $deb ]]; then
    (cd "$dir" && apt-get download "$p:$arch" >/dev/null 2>&1) ||
      { echo "error: apt-get download $p:$arch failed" >&2; return 2; }
    deb=$(ls "$dir/${p}"_*_"$arch".deb | head -1)
  fi
  echo "$deb"
}

vm_kernel() {
  local arch=$1 dir=$2 cached
  mkdir -p "$dir"
  _vm_kernel_pkg() {
    apt-cache depends "linux-image-$arch:$arch" 2>/dev/null |
      awk '/Depends: linux-image-[0-9]/{sub(":'"$arch"'","",$2); print $2; exit}'
  }
  vm_pkg=$(_vm_kernel_pkg)
  if [[ -z $vm_pkg ]] && ! ls "$dir"/linux-image-*-"$arch"_*.deb >/dev/null 2>&1; then
    # A fresh machine may have no apt lists (or no foreign architecture) yet: fetch them once.
    if [[ $arch != "$(dpkg --print-architecture)" ]] &&
      ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
      dpkg --add-architecture "$arch" || true
    fi
    apt-get update -qq >/dev/null 2>&1 || true
    vm_pkg=$(_vm_kernel_pkg)
  fi
  if [[ -z $vm_pkg ]]; then  # no apt lists: use a cached package
    cached=$(ls "$dir"/linux-image-*-"$arch"_*.deb 2>/dev/null | head -1 || true)
    [[ -n $cached ]] && vm_pkg=$(basename "$cached" | sed 's/_.*//')
  fi
  [[ -n $vm_pkg ]] ||
    { echo "error: apt-cache knows no linux-image-$arch:$arch dependency (apt-get update)" >&2; return 2; }
  vm_kver=${vm_pkg#linux-image-}
  local kdir=$dir/$vm_pkg deb
  if [[ ! -f $kdir/.extracted ]]; then
    deb=$(vm_fetch "$arch" "$vm_pkg" "$dir") || return 2
    rm -rf "$kdir"
    dpkg-deb -x "$deb" "$kdir"
    touch "$kdir/.extracted"
  fi
  vm_vmlinuz=$kdir/boot/vmlinuz-$vm_kver
  vm_moddir=$kdir/lib/modules/$vm_kver
  [[ -f $vm_vmlinuz && -d $vm_moddir ]] || { echo "error: $vm_pkg has no vmlinuz/modules" >&2; return 2; }
}

vm_modules() {
  local root=$1 m path base
  shift
  declare -A _vm_seen=()
  local -a _vm_order=()
  _vm_find() {
    find "$vm_moddir/kernel" -name "$1.ko" -o -name "$1.ko.xz" -o -name "$1.ko.zst" -o -name "$1.ko.gz" | head -1
  }
  _vm_add() {
    local name=$1 p deps d
    [[ -n ${_vm_seen[$name]:-} ]] && return 0
    _vm_seen[$name]=1
    p=$(_vm_find "$name")
    [[ -n $p ]] || { echo "error: module $name not in $vm_pkg" >&2; return 2; }
    deps=$(modinfo -F depends "$p" | tr ',' ' ')
    for d in $deps; do _vm_add "$d" || return 2; done
    _vm_order+=("$p")
  }
  for m in "$@"; do _vm_add "$m" || return 2; done
  mkdir -p "$root/lib/modules"
  : >"$root/modules.order"
  for path in "${_vm_order[@]}"; do
    base=$(basename "$path")
    case $base in
      *.ko.xz) xz -dc "$path" >"$root/lib/modules/${base%.xz}"; base=${base%.xz} ;;
      *.ko.zst) zstd -qdc "$path" >"$root/lib/modules/${base%.zst}"; base=${base%.zst} ;;
      *.ko.gz) gzip -dc "$path" >"$root/lib/modules/${base%.gz}"; base=${base%.gz} ;;
      *) cp "$path" "$root/lib/modules/$base" ;;
    esac
    echo "$base" >>"$root/modules.order"
  done
}

vm_pack() {
  (cd "$1" && find . | cpio -o -H newc --quiet | gzip -1) >"$2"
}

vm_exit_status() {
  tr -d '\r' <"$1" | sed -n "s/^$2=\([0-9]*\).*/\1/p" | tail -1
}
