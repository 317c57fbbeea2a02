#!/usr/bin/env bash
# Makes (once) the Debian 12 minbase root the installed-system test boots with systemd-nspawn,
# and prints its path. usage: make_root.sh CACHE_DIR
#
# The root is cached as CACHE_DIR/root-<key>, where the key hashes this script (it holds the
# package list), so a change to it builds a fresh root and an unchanged one is reused. A half-made
# root (debootstrap interrupted) is never reused: the finished root is renamed into place last.
#
# The mirror is read from this machine's own apt sources (deb822 .sources or one-line .list),
# never written into the repository. GRASP_DEBOOTSTRAP_MIRROR overrides it.
set -euo pipefail
CACHE=${1:?usage: make_root.sh CACHE_DIR}
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

# What the root needs besides minbase: systemd as PID 1 (systemd, systemd-sysv, dbus), and the
# OpenSSH server the deploy check logs in to. The grasp packages' own dependencies are not here:
# apt installs them from the mirror when the test installs the .debs, so their declarations are tried.
INCLUDE=systemd,systemd-sysv,dbus,openssh-server,ca-certificates

apt_mirror() {
  local f uri
  if [ -n "${GRASP_DEBOOTSTRAP_MIRROR:-}" ]; then echo "$GRASP_DEBOOTSTRAP_MIRROR"; return; fi
  # deb822: the URIs of the first stanza whose Suites has bookworm (not bookworm-security).
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    uri=$(awk 'BEGIN{RS=""; FS="\n"}
      { u=""; s="";
        for (i=1;i<=NF;i++) { if ($i ~ /^URIs:/) u=$i; if ($i ~ /^Suites:/) s=$i }
        if (s ~ /(^|[ \t])bookworm([ \t]|$)/ && u != "") { sub(/^URIs:[ \t]*/, "", u); split(u, a, " "); print a[1]; exit } }' "$f")
    if [ -n "$uri" ]; then echo "$uri"; return; fi
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    uri=$(awk '$1=="deb" && $0 ~ /[ \t]bookworm[ \t]/ { for (i=2;i<=NF;i++) if ($i ~ /^[a-z]+:\/\//) { print $i; exit } }' "$f")
    if [ -n "$uri" ]; then echo "$uri"; return; fi
  done
  echo "make_root.sh: no bookworm mirror in this machine's apt sources (set GRASP_DEBOOTSTRAP_MIRROR)" >&2
  return 1
}

command -v debootstrap >/dev/null || { echo "make_root.sh: debootstrap is not installed (./grasp setup installs it)" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || { echo "make_root.sh: needs root (debootstrap, nspawn)" >&2; exit 1; }

KEY=$(sha256sum "$HERE/make_root.sh" | cut -c1-12)
ROOT="$CACHE/root-$KEY"
if [ -x "$ROOT/lib/systemd/systemd" ]; then echo "$ROOT"; exit 0; fi

mkdir -p "$CACHE"
MIRROR=$(apt_mirror)
TMP="$CACHE/tmp-root-$KEY.$$"
rm -rf "$TMP"
trap 'rm -rf "$TMP"' EXIT
echo "make_root.sh: debootstrap --variant=minbase bookworm (this runs once; cached as $ROOT)" >&2
# This machine's apt cache doubles as debootstrap's: packages already downloaded are not fetched again.
debootstrap --variant=minbase --include="$INCLUDE" --cache-dir=/var/cache/apt/archives bookworm "$TMP" "$MIRROR" \
  >"$CACHE/debootstrap.log" 2>&1 || {
  tail -n 20 "$CACHE/debootstrap.log" >&2
  echo "make_root.sh: debootstrap failed (log: $CACHE/debootstrap.log)" >&2
  exit 1
}
# The root's apt uses this machine's sources (the security suite too, when it has one), in place
# of the one line debootstrap wrote; both at once would name every suite twice.
if ls /etc/apt/sources.list.d/*.sources >/dev/null 2>&1 || [ -f /etc/apt/sources.list ]; then
  rm -f "$TMP/etc/apt/sources.list"
  cp /etc/apt/sources.list.d/*.sources "$TMP/etc/apt/sources.list.d/" 2>/dev/null || true
  [ ! -f /etc/apt/sources.list ] || cp /etc/apt/sources.list "$TMP/etc/apt/sources.list"
fi
# Keep the image small and the boot quiet: no docs, no manuals, no getty on the pipe console.
rm -rf "$TMP/var/cache/apt/archives/"*.deb "$TMP/usr/share/doc/"* "$TMP/usr/share/man/"*
ln -sf /dev/null "$TMP/etc/systemd/system/console-getty.service"
ln -sf /dev/null "$TMP/etc/systemd/system/getty@.service"
echo grasp-test >"$TMP/etc/hostname"
mv "$TMP" "$ROOT"
trap - EXIT
echo "$ROOT"
