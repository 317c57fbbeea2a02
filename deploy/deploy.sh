#!/usr/bin/env bash
# ./grasp deploy USER@HOST [--no-build]: cross-build the aarch64 preset, package grasp-firmware
# (CPack DEB, arm64), copy it to the Pi with scp, install it with apt (which also pulls its
# shared-library dependencies) and restart the service. Needs ssh access with sudo on the Pi.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET="${1:?usage: ./grasp deploy USER@HOST [--no-build]}"
BUILD="$ROOT/build/aarch64"

if [ "${2:-}" != "--no-build" ]; then
  cmake --preset aarch64 -S "$ROOT"
  cmake --build "$BUILD" --target grasp-fw -j"$(nproc)"
  (cd "$BUILD" && cpack -G DEB)
fi
DEB="$(ls -t "$BUILD"/packages/grasp-firmware_*_arm64.deb 2>/dev/null | head -n1 || true)"
[ -n "$DEB" ] || { echo "deploy: no grasp-firmware arm64 .deb under $BUILD/packages" >&2; exit 1; }

echo "deploy: $(basename "$DEB") -> $TARGET"
scp "$DEB" "$TARGET:/tmp/"
# apt installs a local .deb with its dependencies; the conffile /etc/grasp/firmware.json and the
# key /etc/grasp/psk are kept across upgrades.
ssh "$TARGET" "sudo apt-get install -y /tmp/$(basename "$DEB") && sudo systemctl daemon-reload && \
  sudo systemctl restart grasp-fw.service && systemctl --no-pager --lines=5 status grasp-fw.service"
