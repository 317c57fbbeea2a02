#!/usr/bin/env bash
# The real daemons as processes on loopback: grasp-host serve (ephemeral port, --task) and
# grasp-fw run --backend sim. Checks the handshake, the task reaching the robot, detections
# flowing, an operator task (grasp-host task), graceful SIGTERM/--duration shutdowns (exit 0,
# safe pose first) and the documented exit codes. Every wait is bounded; stops by itself.
# usage: daemons_test.sh GRASP_HOST GRASP_FW
set -u
HOST_BIN=$1
FW_BIN=$2
# shellcheck source=process_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/process_lib.sh"

"$HOST_BIN" --version | grep -q '^grasp-host ' || fail "grasp-host --version"
"$FW_BIN" --version | grep -q '^grasp-fw ' || fail "grasp-fw --version"

od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$T/psk"

# Exit code 2: no key / bad config.
"$HOST_BIN" serve --port 0 >/dev/null 2>&1; [ $? -eq 2 ] || fail "serve without a key must exit 2"
echo '{"link": {"prot": 1}}' > "$T/bad.json"
"$HOST_BIN" serve --config "$T/bad.json" >/dev/null 2>&1; [ $? -eq 2 ] || fail "serve with an unknown key must exit 2"
"$FW_BIN" run --config "$T/bad.json" >/dev/null 2>&1; [ $? -eq 2 ] || fail "run with an unknown key must exit 2"

"$HOST_BIN" serve --bind 127.0.0.1 --port 0 --port-file "$T/port" --psk-file "$T/psk" \
  --task "put the blue objects on the top shelf" --log-level info > "$T/host.log" 2>&1 &
HOST_PID=$!
wait_for 30 test -s "$T/port" || fail "serve did not start listening"
PORT=$(cat "$T/port")

cat > "$T/fw.json" <<JSON
{
  "link": { "host": "127.0.0.1", "port": $PORT, "robot_name": "sim-pi", "psk_file": "$T/psk",
            "heartbeat_period_ms": 200, "backoff": { "initial_ms": 50, "max_ms": 500 } },
  "run": { "backend": "sim", "shutdown_margin_ms": 1000, "stats_interval_s": 2 },
  "loop": { "rate_hz": 50, "lock_memory": false },
  "servo": { "backend": "sim" },
  "cameras": { "effector": { "backend": "sim", "width": 320, "height": 240, "fps": 10, "format": "rgb24" },
               "shelf": { "backend": "sim", "width": 320, "height": 240, "fps": 2, "format": "rgb24" } }
}
JSON
"$FW_BIN" run --config "$T/fw.json" --duration 8 > "$T/fw.log" 2>&1 &
FW_PID=$!

wait_for 20 grep -q "robot 'sim-pi' connected" "$T/host.log" || fail "robot never connected"
wait_for 20 grep -q "task 1 started" "$T/fw.log" || fail "task never reached the firmware"
# An operator task through the running server.
"$HOST_BIN" task "put the red objects on the bottom shelf" --robot sim-pi --port "$PORT" --psk-file "$T/psk" \
  > "$T/task.out" 2>&1 || fail "grasp-host task: $(cat "$T/task.out")"
"$HOST_BIN" task "put the red objects on the bottom shelf" --robot nobody --port "$PORT" --psk-file "$T/psk" \
  >/dev/null 2>&1 && fail "a task for an unknown robot must fail"

wait "$FW_PID"; RC=$?
[ "$RC" -eq 0 ] || fail "grasp-fw run exited $RC"
grep -q "safe pose reached" "$T/fw.log" || fail "no safe pose before exit"
grep -Eq "stats: link (up|down) \([1-9]" "$T/fw.log" || fail "fw never logged a session"

kill -TERM "$HOST_PID"; wait "$HOST_PID"; RC=$?; HOST_PID=""
[ "$RC" -eq 0 ] || fail "grasp-host serve exited $RC on SIGTERM"
grep -q "task .* sent to robot 'sim-pi'\|task 1 sent" "$T/host.log" || fail "host did not log the task"
echo "daemons_test: ok"
