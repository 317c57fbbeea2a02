#!/bin/sh
# Runs inside the booted test container as the oneshot unit grasp-system-check.service, with
# systemd as PID 1: installs the packages the way a user does (apt-get, so the declared
# dependencies are tried, and the maintainer scripts run against a live systemd), checks what
# the installed system does, writes one line per check to /var/tmp/grasp-system/result
# ("ok: ..." or "FAIL: ..."), then powers the container off. The host side (system_test.sh)
# reads the result file after the container exits.
#
# No network inside (--private-network): every dependency is already in the root, so an
# unsatisfiable Depends fails the install here instead of being fetched.
set -u
D=/var/tmp/grasp-system
OUT=$D/result
: >"$OUT"
ok() { echo "ok: $*" >>"$OUT"; }
fail() { echo "FAIL: $*" >>"$OUT"; }
log() { echo "$*" >>"$D/log"; }

# wait_for SECONDS COMMAND...: polls once a second, so a slow start is not a failure.
wait_for() {
  n=$1; shift
  while [ "$n" -gt 0 ]; do
    if "$@" >/dev/null 2>&1; then return 0; fi
    sleep 1; n=$((n - 1))
  done
  return 1
}

# listening PORT: a TCP socket in LISTEN (state 0A) on PORT, from /proc (minbase has no ss).
listening() {
  hex=$(printf '%04X' "$1")
  awk -v p=":$hex" '$2 ~ p"$" && $4 == "0A" { found=1 } END { exit !found }' /proc/net/tcp /proc/net/tcp6
}

finish() {
  journalctl --no-pager -b >"$D/journal.txt" 2>&1 || true
  echo done >>"$OUT"
  systemctl --no-block poweroff
  exit 0
}

# 1. Install as a user does.
if DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    "$D"/debs/*.deb >"$D/apt.log" 2>&1; then
  ok "apt-get installed $(ls "$D"/debs | tr '\n' ' ')"
else
  fail "apt-get install of the packages (tail of apt.log: $(tail -n 3 "$D/apt.log" | tr '\n' ' '))"
  finish
fi

# 2. grasp-host starts as installed: the unit's DynamicUser reads the key through its credential.
if wait_for 20 systemctl is-active --quiet grasp-host.service && wait_for 10 listening 7700; then
  ok "grasp-host.service is active and listens on 7700 after install"
else
  fail "grasp-host.service after install: $(systemctl is-active grasp-host.service), $(journalctl -u grasp-host --no-pager -n 5 -o cat | tr '\n' ' ')"
fi
if systemctl is-enabled --quiet grasp-host.service; then
  ok "grasp-host.service is enabled"
else
  fail "grasp-host.service is not enabled after install"
fi

finish
