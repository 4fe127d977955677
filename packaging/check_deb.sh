#!/usr/bin/env bash
# Checks a built auv-fw .deb without touching this machine's own package database:
#   1. lintian: no errors or warnings (info-level tags are listed, not fatal);
#   2. `dpkg -i` into a scratch root (dpkg --root with its own admin directory, libc6 marked
#      installed there, maintainer scripts run chrootless: the root has no shell of its own),
#      then the conffile registered, `dpkg -V` clean, remove keeps the edited conffile, purge
#      removes it;
#   3. systemd-analyze verify of auv-fw@vehicle.service against the installed root (with this
#      machine's systemd units for the targets it names): exit 0 and no complaint;
#   4. the installed binary runs `--help` (arm64 under qemu-aarch64).
#   packaging/check_deb.sh DEB
set -euo pipefail
deb=${1:?usage: check_deb.sh DEB}
arch=$(dpkg-deb -f "$deb" Architecture)
name=$(basename "$deb")
fail() { echo "check_deb $name: FAIL: $*" >&2; exit 1; }

# 1. lintian
if command -v lintian >/dev/null; then
  tags=$(lintian --allow-root --no-tag-display-limit "$deb" 2>&1 || true)
  if grep -qE '^[EW]: ' <<<"$tags"; then echo "$tags" >&2; fail "lintian errors or warnings"; fi
  info=$(lintian --allow-root -I "$deb" 2>&1 | grep -E '^[IP]: ' | sed 's/^/  /' || true)
  echo "check_deb $name: lintian clean (no E:/W: tags)${info:+; info-level:}"
  if [[ -n $info ]]; then echo "$info"; fi
else
  fail "lintian not installed (apt-get install lintian)"
fi

# 2. dpkg -i into a scratch root
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
admin=$root/var/lib/dpkg
mkdir -p "$admin/updates" "$admin/info" "$admin/triggers"
: >"$admin/available"
printf 'amd64\narm64\n' >"$admin/arch"
# The package's dependencies (libc6, and libstdc++6/libgcc-s1 for a build that links them
# dynamically) marked installed at this machine's versions: the scratch root stands for a
# vehicle computer's base system.
: >"$admin/status"
for dep in $(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed 's/(.*//; s/ //g'); do
  cat >>"$admin/status" <<STATUS
Package: $dep
Status: install ok installed
Priority: optional
Section: libs
Maintainer: scratch root
Architecture: $arch
Multi-Arch: same
Version: $(dpkg-query -W -f='${Version}' "$dep" 2>/dev/null | head -1)
Description: stand-in for the vehicle's $dep

STATUS
  : >"$admin/info/$dep:$arch.list"
done
dpkg_root() { dpkg --root="$root" --force-script-chrootless --force-not-root --log=/dev/null "$@"; }
dpkg_root -i "$deb" >"$root/dpkg.log" 2>&1 || { cat "$root/dpkg.log" >&2; fail "dpkg -i"; }
status=$(dpkg_root -s auv-fw | sed -n 's/^Status: //p')
[[ $status == "install ok installed" ]] || fail "status after dpkg -i is '$status'"
dpkg_root -s auv-fw | grep -q '^ /etc/auv-fw/vehicle.toml [0-9a-f]\{32\}$' ||
  fail "/etc/auv-fw/vehicle.toml not registered as a conffile"
verify=$(dpkg_root -V auv-fw 2>&1 || true)
[[ -z $verify ]] || fail "dpkg -V: $verify"
echo "check_deb $name: dpkg -i into a scratch root: $status, conffile /etc/auv-fw/vehicle.toml registered, dpkg -V clean"

# 3. systemd-analyze verify against the installed root
if command -v systemd-analyze >/dev/null; then
  for u in /lib/systemd/system/*.target /lib/systemd/system/*.slice; do
    [[ -e $root/lib/systemd/system/$(basename "$u") ]] || cp "$u" "$root/lib/systemd/system/"
  done
  out=$(systemd-analyze verify --man=no --root="$root" auv-fw@vehicle.service 2>&1) ||
    { echo "$out" >&2; fail "systemd-analyze verify"; }
  [[ -z $out ]] || { echo "$out" >&2; fail "systemd-analyze verify complained"; }
  echo "check_deb $name: systemd-analyze verify auv-fw@vehicle.service: ok"
else
  fail "systemd-analyze not found (apt-get install systemd)"
fi

# 4. the binary runs
bin=$root/usr/bin/auv_fw
if [[ $arch == arm64 && $(uname -m) != aarch64 ]]; then
  help=$(qemu-aarch64 -L /usr/aarch64-linux-gnu "$bin" --help 2>&1) || fail "auv_fw --help (qemu-aarch64)"
else
  help=$("$bin" --help 2>&1) || fail "auv_fw --help"
fi
echo "check_deb $name: auv_fw --help: $(head -1 <<<"$help")"
# The shipped configuration is valid: --check gets past the file to the interface (this machine
# has no can0: exit 3 naming it), or passes where can0 is up.
run=("$bin")
[[ $arch == arm64 && $(uname -m) != aarch64 ]] && run=(qemu-aarch64 -L /usr/aarch64-linux-gnu "$bin")
rc=0
out=$("${run[@]}" --config "$root/etc/auv-fw/vehicle.toml" --check 2>&1) || rc=$?
[[ $rc == 0 || ( $rc == 3 && $out == *"can.interface: "* ) ]] ||
  { echo "$out" >&2; fail "auv_fw --check of the shipped vehicle.toml (exit $rc)"; }
echo "check_deb $name: auv_fw --config vehicle.toml --check: exit $rc: $out"

# Remove keeps an edited conffile, purge removes it.
echo "# edited" >>"$root/etc/auv-fw/vehicle.toml"
dpkg_root -r auv-fw >"$root/dpkg.log" 2>&1 || { cat "$root/dpkg.log" >&2; fail "dpkg -r"; }
[[ -f $root/etc/auv-fw/vehicle.toml && ! -e $root/usr/bin/auv_fw ]] ||
  fail "dpkg -r: binary still there or edited conffile lost"
dpkg_root -P auv-fw >"$root/dpkg.log" 2>&1 || { cat "$root/dpkg.log" >&2; fail "dpkg -P"; }
[[ ! -e $root/etc/auv-fw/vehicle.toml ]] || fail "dpkg -P left the conffile"
echo "check_deb $name: dpkg -r keeps the edited conffile, dpkg -P removes it: ok"
