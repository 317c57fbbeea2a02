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

# The journal sink: lines under the program's identifier, with a priority, and no timestamp of
# their own (the journal stamps each entry).
msgs=$(journalctl -t grasp-host -o cat --no-pager 2>/dev/null)
if [ -n "$msgs" ] && ! echo "$msgs" | grep -q '^\[20' &&
   journalctl -t grasp-host -o export --no-pager | grep -q '^PRIORITY=6$'; then
  ok "grasp-host logs to the journal as grasp-host, info at priority 6, no duplicate timestamps"
else
  fail "grasp-host's journal lines: $(echo "$msgs" | head -n 2 | tr '\n' ' ')"
fi

# 3. grasp-fw on the shipped config (hardware backend, no calibration): check-config refuses it
#    by name, and the service, started, stops with exit 2 and is not restarted in a loop.
rc=0; err=$(runuser -u grasp -- grasp-fw check-config /etc/grasp/firmware.json 2>&1 >/dev/null) || rc=$?
if [ "$rc" -eq 2 ] && echo "$err" | grep -qi "calibrat"; then
  ok "grasp-fw check-config refuses the shipped, uncalibrated config: $(echo "$err" | head -n 1)"
else
  fail "grasp-fw check-config on the shipped config: exit $rc, want 2 naming the missing calibration: $err"
fi
if systemctl is-enabled --quiet grasp-fw.service; then
  fail "grasp-fw.service was enabled on an uncalibrated config"
else
  ok "grasp-fw.service is left disabled while check-config fails"
fi
systemctl start grasp-fw.service >/dev/null 2>&1 || true
sleep 6
restarts=$(systemctl show -p NRestarts --value grasp-fw.service)
status=$(systemctl show -p ExecMainStatus --value grasp-fw.service)
if [ "$restarts" = 0 ] && [ "$status" = 2 ] && ! systemctl is-active --quiet grasp-fw.service; then
  ok "grasp-fw.service on the shipped config exits 2 and is not restarted (NRestarts=0)"
else
  fail "grasp-fw.service on the shipped config: NRestarts=$restarts, exit status $status, $(systemctl is-active grasp-fw.service)"
fi

# 4. Deploy over real OpenSSH: sshd on 127.0.0.1:2222 with a key made for the test, the repo's
#    ./grasp deploy run from /src against it.
P=2222
mkdir -p /root/.ssh && chmod 700 /root/.ssh
ssh-keygen -q -t ed25519 -N "" -f "$D/id_test" >/dev/null
cat "$D/id_test.pub" >/root/.ssh/authorized_keys && chmod 600 /root/.ssh/authorized_keys
printf 'Host 127.0.0.1\n  StrictHostKeyChecking accept-new\n  UserKnownHostsFile %s/known_hosts\n  BatchMode yes\n' "$D" >/root/.ssh/config
printf 'Port %s\nListenAddress 127.0.0.1\nPasswordAuthentication no\n' "$P" >/etc/ssh/sshd_config.d/grasp-test.conf
systemctl restart ssh.service
if ! wait_for 10 listening "$P"; then fail "sshd does not listen on $P"; finish; fi

# A config the daemon runs with (sim backend, so no devices), edited in place: a conffile edit.
cp "$D/fixtures/firmware-sim.json" /etc/grasp/firmware.json
systemctl restart grasp-fw.service
if wait_for 15 systemctl is-active --quiet grasp-fw.service; then
  ok "grasp-fw.service runs on an edited config (sim backend; Type=notify, so systemd got READY=1)"
else
  fail "grasp-fw.service on the sim config: $(journalctl -u grasp-fw --no-pager -n 8 -o cat | tr '\n' ' ')"
fi
old_pid=$(systemctl show -p MainPID --value grasp-fw.service)
new_version=$(dpkg-deb -f "$D"/newer/grasp-firmware_*.deb Version)

deploy() { (cd /src && ./grasp deploy root@127.0.0.1 --port "$P" --identity "$D/id_test" --arch amd64 \
             --packages "$D/newer") >"$D/deploy-$1.log" 2>&1; }
if deploy upgrade; then
  ok "./grasp deploy over OpenSSH installed the newer package and restarted the service"
else
  fail "./grasp deploy (upgrade): $(tail -n 4 "$D/deploy-upgrade.log" | tr '\n' ' ')"
fi
installed=$(dpkg-query -W -f='${Version}' grasp-firmware)
[ "$installed" = "$new_version" ] && ok "grasp-firmware $installed installed by deploy" ||
  fail "after deploy grasp-firmware is $installed, want $new_version"
if cmp -s "$D/fixtures/firmware-sim.json" /etc/grasp/firmware.json; then
  ok "the upgrade kept the edited conffile /etc/grasp/firmware.json"
else
  fail "the upgrade replaced the edited /etc/grasp/firmware.json"
fi
grep -q "deploy: check-config" "$D/deploy-upgrade.log" && ok "deploy ran check-config" ||
  fail "deploy did not run check-config"
pid=$(systemctl show -p MainPID --value grasp-fw.service)
[ "$pid" != "$old_pid" ] && systemctl is-active --quiet grasp-fw.service &&
  ok "the daemon was restarted into the new binary" || fail "the daemon was not restarted (MainPID $old_pid -> $pid)"

# A config the new binary rejects: deploy stops at check-config and the old daemon keeps running.
running_pid=$(systemctl show -p MainPID --value grasp-fw.service)
sed -i 's/"robot_name": "systest-pi"/"robot_name": "systest-pi", "no_such_key": 1/' /etc/grasp/firmware.json
if deploy rejected; then
  fail "deploy succeeded with a config the binary rejects"
elif grep -q "step 'check-config' failed" "$D/deploy-rejected.log" &&
     [ "$(systemctl show -p MainPID --value grasp-fw.service)" = "$running_pid" ] &&
     systemctl is-active --quiet grasp-fw.service; then
  ok "a rejected config stops deploy at check-config; the running daemon (pid $running_pid) is untouched"
else
  fail "rejected config: $(tail -n 3 "$D/deploy-rejected.log" | tr '\n' ' '); MainPID $(systemctl show -p MainPID --value grasp-fw.service), was $running_pid"
fi
cp "$D/fixtures/firmware-sim.json" /etc/grasp/firmware.json

# A stop under systemd goes to the safe pose before the outputs go off, within TimeoutStopSec.
since=$(date '+%Y-%m-%d %H:%M:%S')
systemctl stop grasp-fw.service
stop_log=$(journalctl -t grasp-fw --since "$since" -o cat --no-pager)
if echo "$stop_log" | grep -q "shutdown: safe pose reached" &&
   [ "$(systemctl show -p Result --value grasp-fw.service)" = success ]; then
  ok "systemctl stop grasp-fw: $(echo "$stop_log" | grep -m1 'shutdown: safe pose reached')"
else
  fail "systemctl stop grasp-fw: Result=$(systemctl show -p Result --value grasp-fw.service); $(echo "$stop_log" | tail -n 4 | tr '\n' ' ')"
fi
# A restart starts from the pose saved at the stop and ramps from it: no snap to home.
since=$(date '+%Y-%m-%d %H:%M:%S')
systemctl start grasp-fw.service
if wait_for 10 sh -c "journalctl -t grasp-fw --since '$since' -o cat --no-pager | grep -q 'start: saved pose from /var/lib/grasp/pose.json'"; then
  ok "a restart ramps from the pose saved at the stop (/var/lib/grasp/pose.json)"
else
  fail "after a restart: $(journalctl -t grasp-fw --since "$since" -o cat --no-pager | grep -m2 'start' | tr '\n' ' ')"
fi
systemctl stop grasp-fw.service


# 5. Purge removes the users, the state and the key.
if DEBIAN_FRONTEND=noninteractive apt-get purge -y grasp-firmware grasp-host >"$D/purge.log" 2>&1; then
  left=""
  getent passwd grasp >/dev/null && left="$left user grasp,"
  getent group grasp >/dev/null && left="$left group grasp,"
  for p in /var/lib/grasp /var/lib/private/grasp-host /etc/grasp /usr/bin/grasp-fw /usr/bin/grasp-host; do
    [ ! -e "$p" ] || left="$left $p,"
  done
  [ -z "$left" ] && ok "purge removed the grasp user, the state and /etc/grasp" || fail "purge left:$left"
else
  fail "apt-get purge: $(tail -n 3 "$D/purge.log" | tr '\n' ' ')"
fi

finish
