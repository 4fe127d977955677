#!/usr/bin/env bash
# Builds auv-fw_<version>_<arch>.deb from a CMake build directory (dpkg-deb, no debian/ tree):
#   packaging/build_deb.sh BUILD_DIR ARCH [OUT_DIR]     e.g. build/linux-arm64 arm64 build/deb
# Contents: /usr/bin/auv_fw (stripped), the systemd template unit auv-fw@.service, the default
# configuration /etc/auv-fw/vehicle.toml (a conffile), the man page, copyright and changelog.
# The version is the CMake project's. Prints the path of the package.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
build=${1:?usage: build_deb.sh BUILD_DIR ARCH [OUT_DIR]}
arch=${2:?usage: build_deb.sh BUILD_DIR ARCH [OUT_DIR]}
out=${3:-$repo/build/deb}
case $arch in
  amd64) strip=strip; triplet=x86_64-linux-gnu ;;
  arm64) strip=aarch64-linux-gnu-strip; triplet=aarch64-linux-gnu ;;
  *) echo "error: ARCH must be amd64 or arm64, got '$arch'" >&2; exit 2 ;;
esac
bin=$build/firmware/linux/auv_fw
[[ -x $bin ]] || { echo "error: $bin not found (build the auv_fw target of $build first)" >&2; exit 2; }
file -b "$bin" | grep -q "$( [[ $arch == arm64 ]] && echo aarch64 || echo x86-64)" ||
  { echo "error: $bin is not an $arch executable: $(file -b "$bin")" >&2; exit 2; }
version=$(sed -n 's/^project([^ ]* VERSION \([0-9.]*\).*/\1/p' "$repo/CMakeLists.txt")
[[ -n $version ]] || { echo "error: no VERSION in $repo/CMakeLists.txt" >&2; exit 2; }

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
umask 022
chmod 0755 "$root"
install -d "$root/DEBIAN" "$root/usr/bin" "$root/lib/systemd/system" "$root/etc/auv-fw" \
  "$root/usr/share/man/man1" "$root/usr/share/doc/auv-fw" "$root/usr/share/lintian/overrides"
install -m 0755 "$bin" "$root/usr/bin/auv_fw"
"$strip" --strip-unneeded --remove-section=.comment --remove-section=.note "$root/usr/bin/auv_fw"
install -m 0644 "$here/auv-fw@.service" "$root/lib/systemd/system/auv-fw@.service"
install -m 0644 "$here/vehicle.toml" "$root/etc/auv-fw/vehicle.toml"
gzip -9n <"$here/auv_fw.1" >"$root/usr/share/man/man1/auv_fw.1.gz"
install -m 0644 "$here/copyright" "$root/usr/share/doc/auv-fw/copyright"
if [[ -s $here/lintian-overrides ]]; then
  install -m 0644 "$here/lintian-overrides" "$root/usr/share/lintian/overrides/auv-fw"
else
  rmdir -p --ignore-fail-on-non-empty "$root/usr/share/lintian/overrides"
fi
date_rfc=$(date -R -d @"${SOURCE_DATE_EPOCH:-$(git -C "$repo" log -1 --format=%ct 2>/dev/null || date +%s)}")
cat <<CHANGELOG | gzip -9n >"$root/usr/share/doc/auv-fw/changelog.gz"
auv-fw ($version) unstable; urgency=medium

  * Built from the project's repository; see its git history.

 -- AUV formation firmware <auv-fw@users.noreply.github.com>  $date_rfc
CHANGELOG
for s in postinst prerm postrm; do install -m 0755 "$here/$s" "$root/DEBIAN/$s"; done
echo /etc/auv-fw/vehicle.toml >"$root/DEBIAN/conffiles"

# libc6 is the only run-time dependency (libstdc++/libgcc are linked in by the arm64
# toolchain file; on amd64 they are the host's). Its minimum version: the newest GLIBC_x.y
# symbol version the binary uses.
if [[ $arch == arm64 ]]; then objdump=aarch64-linux-gnu-objdump; else objdump=objdump; fi
glibc=$("$objdump" -T "$root/usr/bin/auv_fw" | grep -o 'GLIBC_[0-9.]*' | sed 's/GLIBC_//' |
        sort -V | tail -1)
depends="libc6 (>= $glibc)"
needed=$("$objdump" -p "$root/usr/bin/auv_fw" | awk '/NEEDED/{print $2}')
if grep -q libstdc++ <<<"$needed"; then depends="$depends, libstdc++6 (>= 12)"; fi
if grep -q libgcc_s <<<"$needed"; then depends="$depends, libgcc-s1 (>= 3.0)"; fi
size=$(du -sk --exclude=DEBIAN "$root" | cut -f1)
cat >"$root/DEBIAN/control" <<CONTROL
Package: auv-fw
Version: $version
Architecture: $arch
Maintainer: AUV formation firmware <auv-fw@users.noreply.github.com>
Installed-Size: $size
Depends: $depends
Section: misc
Priority: optional
Description: formation-tracking controller for one autonomous underwater vehicle
 The vehicle program of an AUV fleet flying in formation: it reads its
 navigation, the virtual leader's reference and its neighbours' plans from a
 CAN bus (SocketCAN, CAN FD or classic CAN), runs backstepping, the
 hierarchical Lyapunov DLMPC with a finite-time disturbance observer, the
 conventional DLMPC or a super-twisting sliding-mode controller on an
 absolute-deadline real-time loop, and sends its force command and status.
 .
 One systemd instance per vehicle configuration (auv-fw@NAME.service reads
 /etc/auv-fw/NAME.toml), with the systemd watchdog.
CONTROL
(cd "$root" && find . -path ./DEBIAN -prune -o -type f -printf '%P\0' | sort -z |
  xargs -0 md5sum >DEBIAN/md5sums)
mkdir -p "$out"
deb=$out/auv-fw_${version}_${arch}.deb
dpkg-deb --root-owner-group -Zxz --build "$root" "$deb" >/dev/null
echo "$deb"
