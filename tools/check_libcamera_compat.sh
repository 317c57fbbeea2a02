#!/usr/bin/env bash
# Compile-checks the libcamera backend against a newer libcamera than Debian 12's 0.0.3.
# Raspberry Pi OS ships libcamera >= 0.2 (Orientation instead of Transform, Span<StreamRole>).
# Debian 13's libcamera-dev (0.4.x) is fetched into a private apt state under a temp dir, so
# the system's sources and packages are untouched; the .deb is unpacked, not installed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
mkdir -p "$work/lists/partial"
echo "deb [trusted=yes] http://deb.debian.org/debian trixie main" >"$work/sources.list"
O=(-o "Dir::Etc::sourcelist=$work/sources.list" -o "Dir::Etc::sourceparts=-" -o "Dir::State::Lists=$work/lists"
   -o "APT::Architecture=amd64" -o "APT::Architectures=amd64")
apt-get "${O[@]}" update >/dev/null 2>&1
(cd "$work" && apt-get "${O[@]}" download libcamera-dev >/dev/null 2>&1)
dpkg -x "$work"/libcamera-dev_*.deb "$work/root"
inc="$work/root/usr/include/libcamera"
ver=$(awk '/define LIBCAMERA_VERSION_(MAJOR|MINOR|PATCH)/{printf "%s%s", sep, $3; sep="."}' "$inc/libcamera/version.h")
for headers in /usr/include/libcamera "$inc"; do
  for src in libcamera_camera.cpp libcamera_manager.cpp; do
    g++ -std=c++20 -fsyntax-only -I"$headers" -I"$ROOT/firmware/hal/include" -I"$ROOT/proto/include" -I"$ROOT/proto/image/include" \
        "$ROOT/firmware/hal/src/$src"
  done
  echo "libcamera backend (libcamera_camera.cpp, libcamera_manager.cpp) compiles against $headers"
done
echo "checked: Debian 12 libcamera 0.0.3 and libcamera $ver"
