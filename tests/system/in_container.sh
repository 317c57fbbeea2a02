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


# 5. A full run on the hardware backends: servos on sysfs PWM (a tmpfs tree standing in for
#    /sys/class/pwm, whose duty_cycle files the test reads back), both cameras replaying recorded
#    frames, calibrated (the sim's actuators and homography), connected to the installed
#    grasp-host with the installed key. A task sent with `grasp-host task` moves the outputs; a
#    stop ramps to the safe pose and only then switches them off; a restart starts from there.
PWM=/run/grasp-pwm
# The daemon writes each value at offset 0 with a newline, as sysfs expects; a shorter value
# leaves the stand-in regular file's old tail after that newline, so only the first line counts.
duty() { head -n 1 "$PWM/pwmchip0/pwm$1/duty_cycle"; }
duties() { for c in 0 1 2 3 4 5 6; do printf '%s ' "$(duty $c)"; done; }
enables() { for c in 0 1 2 3 4 5 6; do printf '%s' "$(cat $PWM/pwmchip0/pwm$c/enable)"; done; }
# max_diff_us "A" "B": the largest per-channel difference of two duties() lines, in microseconds.
max_diff_us() { echo "$1|$2" | awk -F'|' '{ n = split($1, a, " "); split($2, b, " "); m = 0
  for (i = 1; i <= n; i++) { d = a[i] - b[i]; if (d < 0) d = -d; if (d > m) m = d } print int(m / 1000) }'; }
# The test config's safe pose is its home pose (where the start ramp ended) for the six arm
# channels; the claw keeps what it holds (fsm.safe_pose_keeps_claw).
arm_part() { echo "$1" | cut -d' ' -f1-6; }
mkdir -p $PWM/pwmchip0
: >$PWM/pwmchip0/export
for c in 0 1 2 3 4 5 6; do
  mkdir -p $PWM/pwmchip0/pwm$c
  for f in period duty_cycle enable; do echo 0 >$PWM/pwmchip0/pwm$c/$f; done
done
chown -R grasp:grasp $PWM
mkdir -p /srv/grasp-frames && cp -r "$D/fixtures/frames/." /srv/grasp-frames/
# The unit's ProtectSystem=strict keeps /run read-only to the daemon: the stand-in tree needs a
# drop-in, as a user's own customisation would (the real /sys/class/pwm is writable as is).
mkdir -p /etc/systemd/system/grasp-fw.service.d
printf '[Service]\nReadWritePaths=%s\n' "$PWM" >/etc/systemd/system/grasp-fw.service.d/systest-pwm.conf
systemctl daemon-reload
rm -f /var/lib/grasp/pose.json
cp "$D/fixtures/firmware-hw.json" /etc/grasp/firmware.json
if ! out=$(runuser -u grasp -- grasp-fw check-config /etc/grasp/firmware.json 2>&1 >/dev/null); then
  fail "check-config on the hardware test config: $out"
fi
since=$(date '+%Y-%m-%d %H:%M:%S')
systemctl start grasp-fw.service
fwlog() { journalctl -t grasp-fw --since "$since" -o cat --no-pager; }
if wait_for 40 sh -c "journalctl -t grasp-fw --since '$since' -o cat --no-pager | grep -q 'the controller has the arm'" &&
   [ "$(enables)" = 1111111 ]; then
  ok "grasp-fw on sysfs PWM + replay cameras: outputs enabled, start ramp done ($(fwlog | grep -m1 -o 'ramp at home after [^;]*'))"
else
  fail "grasp-fw on the hardware test config: enables $(enables); $(fwlog | tail -n 5 | tr '\n' ' ')"
fi
if wait_for 15 sh -c "journalctl -t grasp-host --since '$since' -o cat --no-pager | grep -q \"robot 'systest-pi' connected\""; then
  ok "the robot connected to the installed grasp-host with the installed key"
else
  fail "grasp-host never saw robot systest-pi: $(journalctl -t grasp-host -o cat --no-pager | tail -n 4 | tr '\n' ' ')"
fi
before=$(duties)
task_out=$(grasp-host task "put the blue objects on the top shelf" --robot systest-pi 2>&1) || true
n=15
while [ "$n" -gt 0 ] && [ "$(max_diff_us "$before" "$(duties)")" -le 20 ]; do n=$((n - 1)); sleep 1; done
after=$(duties)
moved=$(max_diff_us "$before" "$after")
if echo "$task_out" | grep -q "sent to robot 'systest-pi'" && [ "$moved" -gt 20 ] &&
   fwlog | grep -q "task .* started"; then
  ok "grasp-host task moved the arm: pulses $before-> $after(up to $moved us)"
else
  fail "task on the hardware config: '$task_out'; pulses moved $moved us; $(fwlog | tail -n 4 | tr '\n' ' ')"
fi
# The stop, watched at the outputs: the pulses ramp to the safe pose -- no change between two
# polls larger than the slew limits allow in the time between them (the test config's fastest
# channel, a wrist servo, moves at most 67 us per 20 ms tick) -- and only then go off. The last
# poll with the outputs on may be a tick before the end of the move: within 67 us of the pose.
systemctl stop --no-block grasp-fw.service
prev=$(duties); last_on=$prev; worst=0; excess=""; polls=0
t_prev=$(date +%s%N)
while [ "$polls" -lt 2000 ] && [ "$(enables)" = 1111111 ]; do
  cur=$(duties); t_now=$(date +%s%N)
  # Switching off writes duty 0 to each channel, then enable 0: a poll that sees a 0 is that step.
  case " $cur" in *" 0 "*) break ;; esac
  d=$(max_diff_us "$prev" "$cur"); allowed=$(( ((t_now - t_prev) / 20000000 + 2) * 67 ))
  [ "$d" -gt "$worst" ] && worst=$d
  [ "$d" -gt "$allowed" ] && excess="$excess ${d}us>${allowed}us"
  prev=$cur; last_on=$cur; t_prev=$t_now; polls=$((polls + 1)); sleep 0.02
done
wait_for 25 sh -c '! systemctl is-active --quiet grasp-fw.service' || true
off=$(enables); stopped=$(duties)
if [ "$off" = 0000000 ] && [ "$stopped" = "0 0 0 0 0 0 0 " ] && [ -z "$excess" ] &&
   [ "$(max_diff_us "$(arm_part "$last_on")" "$(arm_part "$before")")" -le 67 ] && fwlog | grep -q "shutdown: safe pose reached"; then
  ok "systemctl stop on sysfs PWM: ramped to the safe pose ($last_on) in $polls polls (largest change between polls $worst us), then pulses and outputs off"
else
  fail "stop on sysfs PWM: enables $off; steps over the slew limit:${excess:- none}; pulses after the stop $stopped; last pulses on $last_on, home $before"
fi
# Restart: the first pulses written are the last ones before the stop (the saved pose), not neutral.
all_written() { for c in 0 1 2 3 4 5 6; do
  [ "$(cat $PWM/pwmchip0/pwm$c/enable)" = 1 ] && [ "$(duty $c)" != 0 ] || return 1; done; }
systemctl start --no-block grasp-fw.service
first=""
n=1000
while [ "$n" -gt 0 ]; do
  if all_written; then first=$(duties); break; fi
  n=$((n - 1)); sleep 0.01
done
jump=$( [ -n "$first" ] && max_diff_us "$last_on" "$first" || echo 99999)
if [ "$jump" -le 134 ]; then
  ok "restart on sysfs PWM starts at the stopped pose (first pulses within $jump us of it)"
else
  fail "restart on sysfs PWM: first pulses '$first' vs the pose at the stop '$last_on' ($jump us)"
fi
systemctl stop grasp-fw.service
cp "$D/fixtures/firmware-sim.json" /etc/grasp/firmware.json

# 6. Purge removes the users, the state and the key.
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
