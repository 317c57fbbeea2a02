#!/usr/bin/env bash
# ./grasp deploy USER@HOST [--port N] [--identity FILE] [--arch arm64|amd64] [--with-host]
#                [--no-build | --packages DIR]: cross-build the aarch64
# preset, package grasp-firmware (CPack DEB, arm64), copy it to the Pi with scp, install it with apt
# (which also pulls its shared-library dependencies), check the installed config with the new
# binary, and restart the service. --with-host also installs the arm64 grasp-host package
# (embedded detector, no GroundingDINO) and restarts grasp-host, for a Pi that runs both daemons.
# --no-build uses the packages already in build/aarch64/packages; --packages DIR uses the ones in
# DIR (e.g. a CI artifact) and builds nothing. --port and --identity go to ssh and scp (-p/-P, -i).
# --arch amd64 deploys amd64 packages (an x86 mini-PC robot; the native build's packages) instead.
# Works against any host with OpenSSH: as root it runs the commands directly, as another user
# through sudo.
#
# Steps, each named in the message when it fails (exit 1): build, copy (scp), install (apt-get),
# check-config (grasp-fw check-config /etc/grasp/firmware.json as user grasp), restart (systemctl),
# status. A failed check-config leaves the old daemon running: restarting into a config error
# would only park the arm (exit 2, no restart). Usage errors exit 2.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage="usage: ./grasp deploy USER@HOST [--port N] [--identity FILE] [--arch arm64|amd64] [--with-host] [--no-build | --packages DIR]"
die_usage() { echo "deploy: $1" >&2; echo "$usage" >&2; exit 2; }

TARGET="${1:-}"
case "$TARGET" in
  "") die_usage "missing USER@HOST" ;;
  -h|--help) echo "$usage"; exit 0 ;;
  -*) die_usage "the first argument must be USER@HOST, got '$TARGET'" ;;
esac
shift
build=1 with_host=0 arch=arm64 pkg_dir=""
SSH_OPTS=() SCP_OPTS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    --with-host) with_host=1 ;;
    --packages)
      [ $# -ge 2 ] && [ -n "$2" ] || die_usage "--packages needs a directory"
      pkg_dir="$2"; build=0; shift ;;
    --port)
      [ $# -ge 2 ] && [[ "$2" =~ ^[0-9]+$ ]] && [ "$2" -ge 1 ] && [ "$2" -le 65535 ] ||
        die_usage "--port needs a port number in [1, 65535], got '${2:-}'"
      SSH_OPTS+=(-p "$2"); SCP_OPTS+=(-P "$2"); shift ;;
    --identity)
      [ $# -ge 2 ] && [ -n "$2" ] || die_usage "--identity needs a key file"
      [ -r "$2" ] || die_usage "--identity: cannot read '$2'"
      SSH_OPTS+=(-i "$2"); SCP_OPTS+=(-i "$2"); shift ;;
    --arch)
      [ $# -ge 2 ] && { [ "$2" = arm64 ] || [ "$2" = amd64 ]; } || die_usage "--arch must be arm64 or amd64, got '${2:-}'"
      arch="$2"; shift ;;
    *) die_usage "unknown option '$1'" ;;
  esac
  shift
done
if [ "$arch" = arm64 ]; then BUILD="$ROOT/build/aarch64" PRESET=aarch64; else BUILD="$ROOT/build/host" PRESET=host; fi
PKG_DIR="${pkg_dir:-$BUILD/packages}"
[ -d "$PKG_DIR" ] || [ "$build" -eq 1 ] || { echo "deploy: no package directory $PKG_DIR" >&2; exit 1; }

step_failed() { echo "deploy: step '$1' failed (exit $2): $3" >&2; exit 1; }

if [ "$build" -eq 1 ]; then
  "$ROOT/grasp" setup
  targets=(grasp-fw)
  [ "$with_host" -eq 0 ] || targets+=(grasp-host)
  { cmake --preset "$PRESET" -S "$ROOT" &&
    cmake --build "$BUILD" --target "${targets[@]}" -j"$(nproc)" &&
    # cpack packages what the targets above built; only the packages are copied.
    (cd "$BUILD" && cpack -G DEB); } || step_failed build $? "build of the $PRESET preset"
fi
newest() { ls -t "$PKG_DIR"/"$1"_*_"$arch".deb 2>/dev/null | head -n1 || true; }
PKGS=(grasp-firmware)
UNITS=(grasp-fw.service)
if [ "$with_host" -eq 1 ]; then
  PKGS+=(grasp-host)
  UNITS+=(grasp-host.service)
fi
DEBS=()
for p in "${PKGS[@]}"; do
  d="$(newest "$p")"
  [ -n "$d" ] || { echo "deploy: no ${p}_*_${arch}.deb under $PKG_DIR (build without --no-build/--packages)" >&2; exit 1; }
  DEBS+=("$d")
done

echo "deploy: $(for d in "${DEBS[@]}"; do basename "$d"; done | tr '\n' ' ')-> $TARGET"
rc=0; scp ${SCP_OPTS[@]+"${SCP_OPTS[@]}"} "${DEBS[@]}" "$TARGET:/tmp/" || rc=$?
[ "$rc" -eq 0 ] || step_failed copy "$rc" "scp of the package(s) to $TARGET:/tmp/"
remote_debs=$(for d in "${DEBS[@]}"; do printf '/tmp/%s ' "$(basename "$d")"; done)

# apt installs local .debs with their dependencies; the conffiles under /etc/grasp/ and the key
# /etc/grasp/psk are kept across upgrades.
remote() {  # remote STEP WHAT COMMAND
  local rc=0
  echo "deploy: $1"
  ssh ${SSH_OPTS[@]+"${SSH_OPTS[@]}"} "$TARGET" "$3" || rc=$?
  [ "$rc" -eq 0 ] || step_failed "$1" "$rc" "$2 on $TARGET"
}
# As root on the target the commands run directly; as another user, through sudo. The package's
# postinst never restarts a running daemon (an arm mid-task, a fleet's sessions): the restart
# below comes only after the new binary accepted the installed config.
AS_ROOT='as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }'
AS_GRASP='as_grasp() { if [ "$(id -u)" -eq 0 ]; then runuser -u grasp -- "$@"; else sudo -u grasp "$@"; fi; }'
remote install "apt-get install of $remote_debs" \
  "$AS_ROOT; as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y $remote_debs && rm -f $remote_debs"
check="$AS_GRASP; as_grasp grasp-fw check-config /etc/grasp/firmware.json >/dev/null"
[ "$with_host" -eq 0 ] || check+=" && grasp-host check-config /etc/grasp/host.json >/dev/null"
remote check-config "check-config of the installed config (fix the file, then deploy again)" "$check"
remote restart "systemctl restart ${UNITS[*]}" "$AS_ROOT; as_root systemctl daemon-reload && as_root systemctl restart ${UNITS[*]}"
remote status "systemctl status ${UNITS[*]}" "systemctl --no-pager --lines=5 status ${UNITS[*]}"
echo "deploy: done"
