#!/usr/bin/env bash
# ./grasp deploy USER@HOST [--with-host] [--no-build]: cross-build the aarch64 preset, package
# grasp-firmware (CPack DEB, arm64), copy it to the Pi with scp, install it with apt (which also
# pulls its shared-library dependencies) and restart the service. --with-host also installs the
# arm64 grasp-host package (embedded detector, no GroundingDINO) and restarts grasp-host, for a
# Pi that runs both daemons. Needs ssh access with sudo on the Pi.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage="usage: ./grasp deploy USER@HOST [--with-host] [--no-build]"
TARGET="${1:?$usage}"
shift
BUILD="$ROOT/build/aarch64"
build=1 with_host=0
for arg in "$@"; do
  case "$arg" in
    --no-build) build=0 ;;
    --with-host) with_host=1 ;;
    *) echo "deploy: unknown option '$arg'; $usage" >&2; exit 2 ;;
  esac
done

if [ "$build" -eq 1 ]; then
  cmake --preset aarch64 -S "$ROOT"
  targets=(grasp-fw)
  [ "$with_host" -eq 0 ] || targets+=(grasp-host)
  cmake --build "$BUILD" --target "${targets[@]}" -j"$(nproc)"
  # cpack builds the whole preset first (tests included); only the packages are copied.
  (cd "$BUILD" && cpack -G DEB)
fi
newest() { ls -t "$BUILD"/packages/"$1"_*_arm64.deb 2>/dev/null | head -n1 || true; }
DEBS=("$(newest grasp-firmware)")
UNITS=(grasp-fw.service)
if [ "$with_host" -eq 1 ]; then
  DEBS+=("$(newest grasp-host)")
  UNITS+=(grasp-host.service)
fi
for d in "${DEBS[@]}"; do
  [ -n "$d" ] || { echo "deploy: a package is missing under $BUILD/packages (build without --no-build)" >&2; exit 1; }
done

echo "deploy: $(for d in "${DEBS[@]}"; do basename "$d"; done | tr '\n' ' ')-> $TARGET"
scp "${DEBS[@]}" "$TARGET:/tmp/"
remote_debs=$(for d in "${DEBS[@]}"; do printf '/tmp/%s ' "$(basename "$d")"; done)
# apt installs local .debs with their dependencies; the conffiles under /etc/grasp/ and the
# key /etc/grasp/psk are kept across upgrades.
ssh "$TARGET" "sudo apt-get install -y $remote_debs && sudo systemctl daemon-reload && \
  sudo systemctl restart ${UNITS[*]} && systemctl --no-pager --lines=5 status ${UNITS[*]}"
