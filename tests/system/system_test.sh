#!/usr/bin/env bash
# The installed-system test. usage: system_test.sh HOST_BUILD_DIR
#
# Boots a Debian 12 minbase root with systemd as PID 1 (systemd-nspawn -b), installs the freshly
# built amd64 .debs in it with apt, and checks what the installed system does
# (tests/system/in_container.sh, run inside by a oneshot unit that powers the container off).
#
# Roots, all under HOST_BUILD_DIR/../system (so later runs reuse them):
#   root-<key>        debootstrap minbase + systemd (make_root.sh), made once;
#   deps-<key>        that root plus the packages' declared dependencies, keyed by the .debs'
#                     Depends fields, so a changed dependency list makes a new one;
#   run/              an overlay over deps-<key> for this run only (the lower root stays clean).
# Needs root, debootstrap and systemd-container (./grasp setup installs them).
set -euo pipefail
HOST_BUILD=$(cd "${1:?usage: system_test.sh HOST_BUILD_DIR}" && pwd)
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CACHE="$(dirname "$HOST_BUILD")/system"
fail() { echo "FAIL: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "the installed-system test needs root (debootstrap, systemd-nspawn)"
command -v systemd-nspawn >/dev/null || fail "systemd-nspawn is missing (./grasp setup installs systemd-container)"

t0=$(date +%s)
step() { echo "system_test: [$(($(date +%s) - t0)) s] $*"; }

# The packages under test.
(cd "$HOST_BUILD" && cpack -G DEB >/dev/null) || fail "cpack in $HOST_BUILD"
ARCH=$(dpkg --print-architecture)
DEBS=()
for p in grasp-host grasp-firmware; do
  deb=$(ls -t "$HOST_BUILD"/packages/"$p"_*_"$ARCH".deb 2>/dev/null | head -n1 || true)
  [ -n "$deb" ] || fail "no $p package for $ARCH in $HOST_BUILD/packages"
  DEBS+=("$deb")
done

BASE=$(bash "$HERE/make_root.sh" "$CACHE")
step "base root $BASE"

# The dependency layer: install the packages once (which pulls their Depends from the mirror),
# then purge them again, leaving the dependencies. The test proper installs into a copy of it.
DEPS_KEY=$( { echo layer-v1; basename "$BASE";
              for d in "${DEBS[@]}"; do dpkg-deb -f "$d" Depends; done; } | sha256sum | cut -c1-12)
DEPS="$CACHE/deps-$DEPS_KEY"
nspawn_cmd() {  # nspawn_cmd ROOT COMMAND...: one command in the root, not booted, machine's network
  systemd-nspawn -q -D "$1" -M grasp-systest --register=no --keep-unit --pipe "${@:2}"
}
if [ ! -x "$DEPS/lib/systemd/systemd" ]; then
  step "dependency layer deps-$DEPS_KEY (once per Depends change)"
  rm -rf "$DEPS.tmp" && cp -a "$BASE" "$DEPS.tmp"
  mkdir -p "$DEPS.tmp/var/tmp/deps"
  cp "${DEBS[@]}" "$DEPS.tmp/var/tmp/deps/"
  # This machine's apt cache is bound in: `./grasp setup` has just downloaded most of these .debs
  # into it, so apt inside reuses them instead of fetching them again (and the layer keeps none).
  nspawn_cmd "$DEPS.tmp" --bind=/var/cache/apt/archives env DEBIAN_FRONTEND=noninteractive sh -c \
    'apt-get update -qq && apt-get install -y -qq --no-install-recommends /var/tmp/deps/*.deb &&
     apt-get purge -y -qq grasp-host grasp-firmware && rm -rf /var/tmp/deps /etc/grasp /var/lib/apt/lists/*' \
    >"$CACHE/deps.log" 2>&1 ||
    { tail -n 20 "$CACHE/deps.log" >&2; rm -rf "$DEPS.tmp"; fail "making the dependency layer (log: $CACHE/deps.log)"; }
  mv "$DEPS.tmp" "$DEPS"
  # Only the newest layer is kept (each is about a gigabyte).
  for old in "$CACHE"/deps-*; do [ "$old" = "$DEPS" ] || rm -rf "$old"; done
fi

# This run's root: an overlay over the dependency layer, or a copy where overlayfs is refused.
RUN="$CACHE/run"
cleanup() {
  mountpoint -q "$RUN/merged" 2>/dev/null && umount "$RUN/merged"
  rm -rf "$RUN"
}
cleanup
trap cleanup EXIT
mkdir -p "$RUN/upper" "$RUN/work" "$RUN/merged"
if ! mount -t overlay overlay -o "lowerdir=$DEPS,upperdir=$RUN/upper,workdir=$RUN/work" "$RUN/merged" 2>/dev/null; then
  step "overlayfs refused: copying the root instead"
  rmdir "$RUN/merged" && cp -a "$DEPS" "$RUN/merged"
fi
R="$RUN/merged"
IN="$R/var/tmp/grasp-system"
mkdir -p "$IN/debs" "$IN/newer" "$R/src/deploy"
cp "${DEBS[@]}" "$IN/debs/"
cp -r "$HERE/fixtures" "$IN/fixtures"
# The full run's inputs: recorded frames for the replay cameras, and a calibrated config for the
# hardware backends (the sim's actuators and shelf homography, from grasp-bench).
python3 "$HERE/make_frames.py" "$IN/fixtures/frames" || fail "make_frames.py"
"$HOST_BUILD/bin/grasp-bench" sim-config --out "$RUN/sim-config.json" >/dev/null || fail "grasp-bench sim-config"
python3 "$HERE/make_hw_config.py" "$RUN/sim-config.json" /run/grasp-pwm /srv/grasp-frames \
  >"$IN/fixtures/firmware-hw.json" || fail "make_hw_config.py"
# The upgrade deploy installs: the same packages repacked as a newer version.
for d in "${DEBS[@]}"; do
  x="$RUN/repack"; rm -rf "$x"; dpkg-deb -R "$d" "$x"
  v="$(dpkg-deb -f "$d" Version)+systest1"
  sed -i "s/^Version: .*/Version: $v/" "$x/DEBIAN/control"
  dpkg-deb -b "$x" "$IN/newer/$(dpkg-deb -f "$d" Package)_${v}_$ARCH.deb" >/dev/null
done
rm -rf "$RUN/repack"
# What ./grasp deploy runs from: the repo's entry script and deploy.sh.
cp "$HERE/../../grasp" "$R/src/grasp"
cp "$HERE/../../deploy/deploy.sh" "$R/src/deploy/deploy.sh"
install -m 0755 "$HERE/in_container.sh" "$R/usr/local/sbin/grasp-system-check"
cat >"$R/etc/systemd/system/grasp-system-check.service" <<'EOF'
[Unit]
Description=GRASP installed-system checks (tests/system/in_container.sh)
After=multi-user.target
[Service]
Type=oneshot
ExecStart=/usr/local/sbin/grasp-system-check
StandardOutput=journal
[Install]
WantedBy=multi-user.target
EOF
ln -sf /etc/systemd/system/grasp-system-check.service "$R/etc/systemd/system/multi-user.target.wants/"

step "booting the container (systemd-nspawn -b, private network)"
rc=0
timeout 300 systemd-nspawn -q -D "$R" -M grasp-systest --register=no --keep-unit --private-network \
  --console=pipe -b >"$CACHE/boot.log" 2>&1 || rc=$?
RESULT="$R/var/tmp/grasp-system/result"
[ -f "$RESULT" ] || fail "the container produced no result (nspawn exit $rc; log: $CACHE/boot.log)"
rm -rf "$CACHE/last-run" && cp -r "$IN" "$CACHE/last-run" 2>/dev/null || true
cat "$RESULT"
grep -q '^done$' "$RESULT" || fail "the checks did not finish (nspawn exit $rc; journal: $CACHE/last-run/journal.txt)"
if grep -q '^FAIL' "$RESULT"; then fail "$(grep -c '^FAIL' "$RESULT") check(s) failed (journal: $CACHE/last-run/journal.txt)"; fi
step "all checks passed"
