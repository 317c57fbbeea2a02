#!/usr/bin/env bash
# ./grasp deploy without a Pi: fake `ssh` and `scp` first on PATH log their argv (and fail on
# demand), the packages come from a directory (--packages DIR, no cross build), and the test checks
# what would have run on the Pi, in order.
# usage: deploy_test.sh SOURCE_DIR
set -uo pipefail
SRC="$1"
# shellcheck source=process_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/process_lib.sh"

mkdir -p "$T/bin" "$T/pkgs" "$T/empty"
# Each fake appends one line "NAME ARG ARG ..." to $T/calls.log.
#   scp fails with FAKE_SCP_RC; ssh fails with FAKE_SSH_RC when its command contains FAKE_SSH_FAIL_ON.
cat > "$T/bin/scp" <<'FAKE'
#!/usr/bin/env bash
echo "scp $*" >> "$CALLS"
exit "${FAKE_SCP_RC:-0}"
FAKE
cat > "$T/bin/ssh" <<'FAKE'
#!/usr/bin/env bash
echo "ssh $*" >> "$CALLS"
if [ -n "${FAKE_SSH_FAIL_ON:-}" ] && [[ "$*" == *"$FAKE_SSH_FAIL_ON"* ]]; then exit "${FAKE_SSH_RC:-1}"; fi
exit 0
FAKE
# A cross build must not start when packages are given.
for tool in cmake cpack; do
  printf '#!/usr/bin/env bash\necho "%s $*" >> "$CALLS"\nexit 1\n' "$tool" > "$T/bin/$tool"
done
chmod +x "$T/bin/"*
# Packages: an older and a newer firmware build (the newest is deployed) and a host package.
touch -d '2026-01-01' "$T/pkgs/grasp-firmware_0.1.0_arm64.deb"
touch "$T/pkgs/grasp-firmware_0.2.0_arm64.deb" "$T/pkgs/grasp-host_0.2.0_arm64.deb"
FW_DEB="$T/pkgs/grasp-firmware_0.2.0_arm64.deb"
HOST_DEB="$T/pkgs/grasp-host_0.2.0_arm64.deb"
# The unit names deploy restarts are the ones deploy/systemd ships.
for u in grasp-fw.service grasp-host.service; do
  [ -f "$SRC/deploy/systemd/$u" ] || fail "deploy/systemd/$u is gone: update this test and deploy.sh"
done

deploy() {  # deploy NAME ARGS... -> $T/NAME.log (stdout+stderr), $T/NAME.calls, $RC
  local name="$1"; shift
  export CALLS="$T/$name.calls"
  : > "$CALLS"
  RC=0
  PATH="$T/bin:$PATH" "$SRC/grasp" deploy "$@" > "$T/$name.log" 2>&1 || RC=$?
}
calls() { cat "$T/$1.calls"; }
line() { sed -n "$2p" "$T/$1.calls"; }
expect_line() {  # expect_line NAME N GLOB
  local got; got="$(line "$1" "$2")"
  # shellcheck disable=SC2053
  [[ "$got" == $3 ]] || fail "$1: call $2 is '$got', want '$3' (all calls: $(calls "$1" | tr '\n' '|'))"
}

# 1. Firmware only: copy the newest firmware .deb to the host, install, check the config, restart, status.
deploy fw pi@robot.local --packages "$T/pkgs"
[ "$RC" -eq 0 ] || fail "deploy --packages exited $RC: $(cat "$T/fw.log")"
[ "$(wc -l < "$T/fw.calls")" -eq 5 ] || fail "fw: want 5 calls, got: $(calls fw | tr '\n' '|')"
expect_line fw 1 "scp $FW_DEB pi@robot.local:/tmp/"
expect_line fw 2 "ssh pi@robot.local *as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y /tmp/grasp-firmware_0.2.0_arm64.deb *"
expect_line fw 3 "ssh pi@robot.local *as_grasp grasp-fw check-config /etc/grasp/firmware.json*"
expect_line fw 4 "ssh pi@robot.local *as_root systemctl daemon-reload && as_root systemctl restart grasp-fw.service"
expect_line fw 5 "ssh pi@robot.local systemctl --no-pager --lines=5 status grasp-fw.service"
calls fw | grep -q "grasp-host" && fail "fw: the host package or unit was touched without --with-host"
calls fw | grep -q "0.1.0" && fail "fw: an older package was deployed"
grep -q "deploy: done" "$T/fw.log" || fail "fw: no 'deploy: done'"

# 2. --with-host adds the host package and its unit to every step.
deploy both pi@robot.local --with-host --packages "$T/pkgs"
[ "$RC" -eq 0 ] || fail "deploy --with-host exited $RC: $(cat "$T/both.log")"
expect_line both 1 "scp $FW_DEB $HOST_DEB pi@robot.local:/tmp/"
expect_line both 2 "ssh pi@robot.local *apt-get install -y /tmp/grasp-firmware_0.2.0_arm64.deb /tmp/grasp-host_0.2.0_arm64.deb *"
expect_line both 3 "*grasp-fw check-config /etc/grasp/firmware.json* && grasp-host check-config /etc/grasp/host.json*"
expect_line both 4 "*systemctl restart grasp-fw.service grasp-host.service"

# 3. A failing scp stops the deploy, names the step and touches nothing on the Pi.
FAKE_SCP_RC=1 deploy scpfail pi@robot.local --packages "$T/pkgs"
[ "$RC" -ne 0 ] || fail "scp failed but deploy exited 0"
grep -q "step 'copy' failed" "$T/scpfail.log" || fail "scpfail: the message does not name the copy step: $(cat "$T/scpfail.log")"
calls scpfail | grep -q "^ssh" && fail "scpfail: ssh ran after a failed copy"

# 4. A config the new binary rejects: named, and the service is not restarted into it.
FAKE_SSH_FAIL_ON="check-config" FAKE_SSH_RC=2 deploy badconf pi@robot.local --packages "$T/pkgs"
[ "$RC" -ne 0 ] || fail "check-config failed but deploy exited 0"
grep -q "step 'check-config' failed (exit 2)" "$T/badconf.log" || fail "badconf: step not named: $(cat "$T/badconf.log")"
calls badconf | grep -q "restart" && fail "badconf: restarted into a bad config"

# 5. A failing install is named too.
FAKE_SSH_FAIL_ON="apt-get" FAKE_SSH_RC=100 deploy aptfail pi@robot.local --packages "$T/pkgs"
[ "$RC" -ne 0 ] || fail "apt-get failed but deploy exited 0"
grep -q "step 'install' failed (exit 100)" "$T/aptfail.log" || fail "aptfail: step not named: $(cat "$T/aptfail.log")"

# 6. Usage: no USER@HOST, an option where USER@HOST belongs, an unknown option -> exit 2, no calls.
for args in "" "--with-host" "pi@robot.local --frobnicate" "pi@robot.local --packages" \
            "pi@robot.local --port 0" "pi@robot.local --port x" "pi@robot.local --identity $T/nokey" \
            "pi@robot.local --arch riscv64"; do
  # shellcheck disable=SC2086
  deploy usage $args
  [ "$RC" -eq 2 ] || fail "deploy '$args' exited $RC, want 2 (usage)"
  grep -q "usage: ./grasp deploy USER@HOST" "$T/usage.log" || fail "deploy '$args': no usage: $(cat "$T/usage.log")"
  [ -s "$T/usage.calls" ] && fail "deploy '$args' ran $(calls usage)"
done

# 7. A package directory without the firmware package: exit 1 naming it, nothing copied.
deploy nopkg pi@robot.local --packages "$T/empty"
[ "$RC" -eq 1 ] || fail "deploy from an empty dir exited $RC, want 1"
grep -q "no grasp-firmware_\*_arm64.deb under $T/empty" "$T/nopkg.log" || fail "nopkg: $(cat "$T/nopkg.log")"
[ -s "$T/nopkg.calls" ] && fail "nopkg: ran $(calls nopkg)"
# 8. --port and --identity reach both ssh and scp; --arch amd64 deploys the amd64 packages.
touch "$T/key" "$T/pkgs/grasp-firmware_0.2.0_amd64.deb"
deploy opts root@10.0.0.5 --port 2222 --identity "$T/key" --arch amd64 --packages "$T/pkgs"
[ "$RC" -eq 0 ] || fail "deploy --port --identity --arch exited $RC: $(cat "$T/opts.log")"
expect_line opts 1 "scp -P 2222 -i $T/key $T/pkgs/grasp-firmware_0.2.0_amd64.deb root@10.0.0.5:/tmp/"
expect_line opts 2 "ssh -p 2222 -i $T/key root@10.0.0.5 *apt-get install -y /tmp/grasp-firmware_0.2.0_amd64.deb *"
[ "$(grep -c "^ssh -p 2222 -i $T/key root@10.0.0.5 " "$T/opts.calls")" -eq 4 ] ||
  fail "opts: not every ssh call carries -p and -i: $(calls opts | tr '\n' '|')"
echo "deploy: all checks passed"
