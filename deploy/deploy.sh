#!/usr/bin/env bash
# ./grasp deploy USER@HOST [--with-host] [--no-build | --packages DIR]: cross-build the aarch64
# preset, package grasp-firmware (CPack DEB, arm64), copy it to the Pi with scp, install it with apt
# (which also pulls its shared-library dependencies), check the installed config with the new
# binary, and restart the service. --with-host also installs the arm64 grasp-host package
# (embedded detector, no GroundingDINO) and restarts grasp-host, for a Pi that runs both daemons.
# --no-build uses the packages already in build/aarch64/packages; --packages DIR uses the ones in
# DIR (e.g. a CI artifact) and builds nothing. Needs ssh access with sudo on the Pi.
#
# Steps, each named in the message when it fails (exit 1): build, copy (scp), install (apt-get),
# check-config (grasp-fw check-config /etc/grasp/firmware.json as user grasp), restart (systemctl),
# status. A failed check-config leaves the old daemon running: restarting into a config error
# would only park the arm (exit 2, no restart). Usage errors exit 2.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage="usage: ./grasp deploy USER@HOST [--with-host] [--no-build | --packages DIR]"
die_usage() { echo "deploy: $1" >&2; echo "$usage" >&2; exit 2; }

TARGET="${1:-}"
case "$TARGET" in
  "") die_usage "missing USER@HOST" ;;
  -h|--help) echo "$usage"; exit 0 ;;
  -*) die_usage "the first argument must be USER@HOST, got '$TARGET'" ;;
esac
shift
BUILD="$ROOT/build/aarch64"
PKG_DIR="$BUILD/packages"
build=1 with_host=0
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    --with-host) with_host=1 ;;
    --packages)
      [ $# -ge 2 ] && [ -n "$2" ] || die_usage "--packages needs a directory"
      PKG_DIR="$2"; build=0; shift ;;
    *) die_usage "unknown option '$1'" ;;
  esac
  shift
done
[ -d "$PKG_DIR" ] || [ "$build" -eq 1 ] || { echo "deploy: no package directory $PKG_DIR" >&2; exit 1; }

step_failed() { echo "deploy: step '$1' failed (exit $2): $3" >&2; exit 1; }

if [ "$build" -eq 1 ]; then
  "$ROOT/grasp" setup
  targets=(grasp-fw)
  [ "$with_host" -eq 0 ] || targets+=(grasp-host)
  { cmake --preset aarch64 -S "$ROOT" &&
    cmake --build "$BUILD" --target "${targets[@]}" -j"$(nproc)" &&
    # cpack builds the whole preset first (tests included); only the packages are copied.
    (cd "$BUILD" && cpack -G DEB); } || step_failed build $? "cross build of the aarch64 preset"
fi
newest() { ls -t "$PKG_DIR"/"$1"_*_arm64.deb 2>/dev/null | head -n1 || true; }
PKGS=(grasp-firmware)
UNITS=(grasp-fw.service)
if [ "$with_host" -eq 1 ]; then
  PKGS+=(grasp-host)
  UNITS+=(grasp-host.service)
fi
DEBS=()
for p in "${PKGS[@]}"; do
  d="$(newest "$p")"
  [ -n "$d" ] || { echo "deploy: no ${p}_*_arm64.deb under $PKG_DIR (build without --no-build/--packages)" >&2; exit 1; }
  DEBS+=("$d")
done

echo "deploy: $(for d in "${DEBS[@]}"; do basename "$d"; done | tr '\n' ' ')-> $TARGET"
rc=0; scp "${DEBS[@]}" "$TARGET:/tmp/" || rc=$?
[ "$rc" -eq 0 ] || step_failed copy "$rc" "scp of the package(s) to $TARGET:/tmp/"
remote_debs=$(for d in "${DEBS[@]}"; do printf '/tmp/%s ' "$(basename "$d")"; done)

# apt installs local .debs with their dependencies; the conffiles under /etc/grasp/ and the key
# /etc/grasp/psk are kept across upgrades.
remote() {  # remote STEP WHAT COMMAND
  local rc=0
  echo "deploy: $1"
  ssh "$TARGET" "$3" || rc=$?
  [ "$rc" -eq 0 ] || step_failed "$1" "$rc" "$2 on $TARGET"
}
remote install "apt-get install of $remote_debs" "sudo apt-get install -y $remote_debs && rm -f $remote_debs"
remote check-config "grasp-fw check-config /etc/grasp/firmware.json (fix the file, then deploy again)" \
  "sudo -u grasp grasp-fw check-config /etc/grasp/firmware.json >/dev/null"
remote restart "systemctl restart ${UNITS[*]}" "sudo systemctl daemon-reload && sudo systemctl restart ${UNITS[*]}"
remote status "systemctl status ${UNITS[*]}" "systemctl --no-pager --lines=5 status ${UNITS[*]}"
echo "deploy: done"
