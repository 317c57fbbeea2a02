#!/usr/bin/env bash
# Packaging checks. usage: packages_test.sh HOST_BUILD_DIR [AARCH64_BUILD_DIR]
#  - builds the DEB packages with cpack in the given build dirs (the aarch64 one gives
#    grasp-firmware and grasp-host for arm64; its binaries must be aarch64 ELFs, and the arm64
#    grasp-host must print --version under qemu-aarch64 -L /);
#  - checks their contents (dpkg-deb -c) and control fields (dpkg-deb -f): grasp-host must not
#    depend on libtorch, grasp-host-gdino (built with Torch) must, and must hold the plugin;
#  - installs the grasp-host package (dpkg -i), runs grasp-host --version, removes it
#    (only as root, since it changes the system; otherwise says so and checks the rest);
#  - runs systemd-analyze verify on the units when systemd-analyze exists.
# Wired as the ctest "packages_test" (label packaging) of the native build.
set -euo pipefail
HOST_BUILD=$(cd "$1" && pwd)
ARM_BUILD=${2:-}; [ -z "$ARM_BUILD" ] || ARM_BUILD=$(cd "$ARM_BUILD" && pwd)
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
fail() { echo "FAIL: $*" >&2; exit 1; }

check_deb() {  # check_deb DEB ARCH PACKAGE BIN UNIT CONF
  local deb=$1 arch=$2 pkg=$3 bin=$4 unit=$5 conf=$6 listing
  listing=$(dpkg-deb -c "$deb")
  for path in "./usr/bin/$bin" "/lib/systemd/system/$unit" "./etc/grasp/$conf"; do  # units: /lib or /usr/lib (merged /usr)
    grep -q "$path\$" <<<"$listing" || fail "$(basename "$deb") lacks $path"
  done
  [ "$(dpkg-deb -f "$deb" Package)" = "$pkg" ] || fail "$(basename "$deb"): Package is not $pkg"
  [ "$(dpkg-deb -f "$deb" Architecture)" = "$arch" ] || fail "$(basename "$deb"): Architecture is not $arch"
  dpkg-deb -I "$deb" conffiles | grep -q "/etc/grasp/$conf" || fail "$(basename "$deb"): $conf is not a conffile"
  dpkg-deb -I "$deb" postinst >/dev/null || fail "$(basename "$deb"): no postinst"
  echo "ok: $(basename "$deb") ($arch) has $bin, $unit, /etc/grasp/$conf"
}

(cd "$HOST_BUILD" && cpack -G DEB >/dev/null) || fail "cpack in $HOST_BUILD"
HOST_ARCH=$(dpkg --print-architecture)
HOST_DEB=$(ls -t "$HOST_BUILD"/packages/grasp-host_*_"$HOST_ARCH".deb | head -n1)
check_deb "$HOST_DEB" "$HOST_ARCH" grasp-host grasp-host grasp-host.service host.json
! dpkg-deb -f "$HOST_DEB" Depends | grep -q libtorch || fail "$(basename "$HOST_DEB") depends on libtorch"
echo "ok: $(basename "$HOST_DEB") does not depend on libtorch"
GDINO_DEB=$(ls -t "$HOST_BUILD"/packages/grasp-host-gdino_*_"$HOST_ARCH".deb 2>/dev/null | head -n1 || true)
if [ -n "$GDINO_DEB" ]; then
  dpkg-deb -c "$GDINO_DEB" | grep -q "./usr/lib/grasp/libgrasp_gdino.so$" || fail "$(basename "$GDINO_DEB") lacks /usr/lib/grasp/libgrasp_gdino.so"
  [ "$(dpkg-deb -f "$GDINO_DEB" Package)" = grasp-host-gdino ] || fail "$(basename "$GDINO_DEB"): Package is not grasp-host-gdino"
  deps=$(dpkg-deb -f "$GDINO_DEB" Depends)
  grep -q libtorch <<<"$deps" || fail "$(basename "$GDINO_DEB") does not depend on libtorch: $deps"
  grep -q "grasp-host (= $(dpkg-deb -f "$HOST_DEB" Version))" <<<"$deps" ||
    fail "$(basename "$GDINO_DEB") does not depend on the grasp-host of its version: $deps"
  echo "ok: $(basename "$GDINO_DEB") has the plugin and depends on libtorch and grasp-host"
elif grep -q "^GRASP_WITH_TORCH:STRING=ON" "$HOST_BUILD/CMakeCache.txt" 2>/dev/null; then
  fail "no grasp-host-gdino_*_$HOST_ARCH.deb although the build has Torch"
else
  echo "note: no grasp-host-gdino package (this build has no Torch)"
fi

elf_machine() { od -An -tx1 -j18 -N2 "$1" | tr -d ' '; }  # ELF e_machine, little-endian: b700 = AArch64

if [ -n "$ARM_BUILD" ]; then
  (cd "$ARM_BUILD" && cpack -G DEB >/dev/null) || fail "cpack in $ARM_BUILD"
  FW_DEB=$(ls -t "$ARM_BUILD"/packages/grasp-firmware_*_arm64.deb | head -n1)
  check_deb "$FW_DEB" arm64 grasp-firmware grasp-fw grasp-fw.service firmware.json
  QEMU=$(command -v qemu-aarch64-static || command -v qemu-aarch64 || true)
  X=$(mktemp -d)
  dpkg-deb -x "$FW_DEB" "$X"
  machine=$(elf_machine "$X/usr/bin/grasp-fw")
  [ "$machine" = "b700" ] || { rm -rf "$X"; fail "grasp-fw in the firmware package is not an aarch64 ELF (e_machine $machine)"; }
  deps=$(dpkg-deb -f "$FW_DEB" Depends)
  for d in libcamera libturbojpeg adduser; do
    grep -q "$d" <<<"$deps" || { rm -rf "$X"; fail "$(basename "$FW_DEB"): Depends lacks $d: $deps"; }
  done
  echo "ok: $(basename "$FW_DEB") Depends: $deps"
  if [ -n "$QEMU" ]; then
    # The packaged binary on its packaged config: --version, then check-config, which must refuse
    # the shipped (uncalibrated) config by name, exit 2, and pass a sim-backend one, exit 0.
    version=$(timeout 60 "$QEMU" -L / "$X/usr/bin/grasp-fw" --version 2>&1) ||
      { rm -rf "$X"; fail "arm64 grasp-fw --version under qemu: $version"; }
    key=$(mktemp); printf '%064d\n' 0 | tr 0 7 >"$key"
    rc=0; out=$(timeout 60 "$QEMU" -L / "$X/usr/bin/grasp-fw" check-config "$X/etc/grasp/firmware.json" --psk-file "$key" 2>&1) || rc=$?
    if [ "$rc" -ne 2 ] || ! grep -qi "calibrat" <<<"$out"; then
      rm -rf "$X" "$key"; fail "arm64 grasp-fw check-config on the shipped config: exit $rc, want 2 naming the calibration: $out"
    fi
    rc=0; out=$(timeout 60 "$QEMU" -L / "$X/usr/bin/grasp-fw" check-config "$SRC/tests/system/fixtures/firmware-sim.json" --psk-file "$key" 2>&1) || rc=$?
    rm -f "$key"
    [ "$rc" -eq 0 ] || { rm -rf "$X"; fail "arm64 grasp-fw check-config on a sim config: exit $rc: $out"; }
    echo "ok: arm64 grasp-fw under qemu: $version; check-config refuses the shipped config (exit 2) and passes a sim one"
  fi
  rm -rf "$X"

  # grasp-host for arm64 (embedded detector; the cross build has no libtorch).
  ARM_HOST_DEB=$(ls -t "$ARM_BUILD"/packages/grasp-host_*_arm64.deb 2>/dev/null | head -n1)
  [ -n "$ARM_HOST_DEB" ] || fail "no grasp-host_*_arm64.deb under $ARM_BUILD/packages"
  check_deb "$ARM_HOST_DEB" arm64 grasp-host grasp-host grasp-host.service host.json
  dpkg-deb -f "$ARM_HOST_DEB" Description | grep -q "without the GroundingDINO" ||
    fail "$(basename "$ARM_HOST_DEB"): the description does not say the package has no GroundingDINO backend"
  X=$(mktemp -d)
  dpkg-deb -x "$ARM_HOST_DEB" "$X"
  machine=$(elf_machine "$X/usr/bin/grasp-host")
  [ "$machine" = "b700" ] || { rm -rf "$X"; fail "grasp-host in the arm64 host package is not an aarch64 ELF (e_machine $machine)"; }
  deps=$(dpkg-deb -f "$ARM_HOST_DEB" Depends)
  grep -q libtorch <<<"$deps" && { rm -rf "$X"; fail "$(basename "$ARM_HOST_DEB") depends on libtorch: $deps"; }
  echo "ok: $(basename "$ARM_HOST_DEB") Depends: $deps"
  if [ -n "$QEMU" ]; then
    rc=0; out=$(GRASP_LINK_PSK=$(printf '%064d' 0 | tr 0 7) timeout 60 "$QEMU" -L / "$X/usr/bin/grasp-host" \
                check-config "$X/etc/grasp/host.json" 2>&1 >/dev/null) || rc=$?
    [ "$rc" -eq 0 ] || { rm -rf "$X"; fail "arm64 grasp-host check-config on its shipped host.json: exit $rc: $out"; }
    echo "ok: arm64 grasp-host check-config passes its shipped host.json under qemu"
    # -L /: the multiarch libraries dpkg installed (-L /usr/aarch64-linux-gnu hangs qemu 7.2 in pthread_create).
    version=$(timeout 60 "$QEMU" -L / "$X/usr/bin/grasp-host" --version 2>&1) || { rm -rf "$X"; fail "arm64 grasp-host --version under qemu: $version"; }
    grep -q "^grasp-host " <<<"$version" || { rm -rf "$X"; fail "arm64 grasp-host --version printed '$version'"; }
    echo "ok: arm64 grasp-host runs under qemu: $version"
  else
    echo "note: qemu-aarch64 not found; the arm64 grasp-host was not run"
  fi
  rm -rf "$X"
fi

if command -v systemd-analyze >/dev/null; then
  # verify resolves ExecStart= binaries: point it at a tree that has them.
  V=$(mktemp -d)
  trap 'rm -rf "$V"' EXIT
  for u in "$SRC"/deploy/systemd/*.service; do
    sed -e "s#/usr/bin/grasp-host#$HOST_BUILD/bin/grasp-host#; s#/usr/bin/grasp-fw#/bin/true#" "$u" > "$V/$(basename "$u")"
  done
  out=$(systemd-analyze verify "$V"/*.service 2>&1) || { echo "$out"; fail "systemd-analyze verify"; }
  # Warnings about the host machine (no systemd running, unknown users) are not unit errors.
  if grep -Ei "unknown (key|section)|invalid|failed to parse" <<<"$out"; then fail "unit syntax"; fi
  echo "ok: systemd-analyze verify (units)"
else
  echo "note: systemd-analyze not available; units not verified"
fi

if [ "$(id -u)" -eq 0 ]; then
  if dpkg -s grasp-host >/dev/null 2>&1; then
    echo "note: grasp-host is installed on this machine already; install/remove check not run"
  else
    had_psk=0; [ -e /etc/grasp/psk ] && had_psk=1
    undo() { dpkg -P grasp-host-gdino >/dev/null 2>&1; dpkg -P grasp-host >/dev/null 2>&1; [ "$had_psk" -eq 1 ] || rm -f /etc/grasp/psk; rmdir /etc/grasp 2>/dev/null || true; }
    dpkg -i "$HOST_DEB" >/dev/null || { undo; fail "dpkg -i $(basename "$HOST_DEB")"; }
    /usr/bin/grasp-host --version | grep -q "^grasp-host " || { undo; fail "installed grasp-host --version"; }
    # Without grasp-host-gdino, asking for gdino names the package to install.
    out=$(/usr/bin/grasp-host detect /dev/null -q x --model /nonexistent.pt 2>&1 || true)
    grep -q "apt install grasp-host-gdino" <<<"$out" || { undo; fail "gdino without the plugin package said: $out"; }
    if [ -n "$GDINO_DEB" ]; then
      dpkg -i "$GDINO_DEB" >/dev/null || { undo; fail "dpkg -i $(basename "$GDINO_DEB")"; }
      out=$(/usr/bin/grasp-host detect /dev/null -q x --model /nonexistent.pt 2>&1 || true)
      dpkg -P grasp-host-gdino >/dev/null 2>&1
      grep -q "GroundingDINO model /nonexistent.pt: no such file" <<<"$out" ||
        { undo; fail "with grasp-host-gdino installed, gdino said: $out"; }
      echo "ok: grasp-host-gdino installs and grasp-host loads its plugin"
    fi
    [ -s /etc/grasp/psk ] || { undo; fail "postinst did not create /etc/grasp/psk"; }
    [ -f /etc/grasp/host.json ] || { undo; fail "no /etc/grasp/host.json after install"; }
    undo
    [ ! -e /usr/bin/grasp-host ] || fail "grasp-host still present after purge"
    echo "ok: grasp-host package installs, runs --version, purges"
  fi
else
  echo "note: not root: the install/remove check of grasp-host was not run"
fi
echo "packages_test: ok"
