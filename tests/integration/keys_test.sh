#!/usr/bin/env bash
# Per-robot keys with the real daemons on loopback: `grasp-host keys` makes a master, a robot's
# key and the operator key; serve runs on the master; grasp-fw (sim) connects with its own key.
# Checks: a second robot with the same name is refused by name while the first is up (and the
# first stays up), a robot holding another robot's key cannot claim its name, a robot's key
# cannot open an operator session, the operator key can. Every wait is bounded; stops by itself.
# usage: keys_test.sh GRASP_HOST GRASP_FW
set -u
HOST_BIN=$1
FW_BIN=$2
# shellcheck source=process_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/process_lib.sh"
FW_PIDS=()
stop_fws() { for p in "${FW_PIDS[@]}"; do kill "$p" 2>/dev/null; done; }
trap 'stop_fws; cleanup' EXIT

"$HOST_BIN" keys new > "$T/master.key" || fail "keys new"
grep -Eq '^[0-9a-f]{64}$' "$T/master.key" || fail "keys new: not 64 hex digits"
"$HOST_BIN" keys derive --master "$T/master.key" --robot sim-pi > "$T/sim-pi.key" || fail "keys derive"
"$HOST_BIN" keys derive --master "$T/master.key" --robot other-pi > "$T/other-pi.key" || fail "keys derive"
"$HOST_BIN" keys operator --master "$T/master.key" > "$T/operator.key" || fail "keys operator"
cmp -s "$T/sim-pi.key" "$T/other-pi.key" && fail "two robots got one key"
"$HOST_BIN" keys derive --master "$T/master.key" --robot '../etc' >/dev/null 2>&1; [ $? -eq 2 ] ||
  fail "keys derive must refuse an unsafe robot name with exit 2"

"$HOST_BIN" serve --bind 127.0.0.1 --port 0 --port-file "$T/port" --master-key-file "$T/master.key" \
  --log-level info > "$T/host.log" 2>&1 &
HOST_PID=$!
wait_for 30 test -s "$T/port" || fail "serve did not start listening"
PORT=$(cat "$T/port")
grep -q "per-robot keys derived from a master key" "$T/host.log" || fail "serve did not log its key mode"

fw_config() {  # NAME KEYFILE -> a sim robot's config on stdout
  cat <<JSON
{
  "link": { "host": "127.0.0.1", "port": $PORT, "robot_name": "$1", "psk_file": "$2",
            "heartbeat_period_ms": 200, "backoff": { "initial_ms": 50, "max_ms": 400 } },
  "run": { "backend": "sim", "shutdown_margin_ms": 500, "stats_interval_s": 2 },
  "loop": { "rate_hz": 50, "lock_memory": false },
  "servo": { "backend": "sim" },
  "cameras": { "effector": { "backend": "sim", "width": 160, "height": 120, "fps": 5, "format": "rgb24" },
               "shelf": { "backend": "sim", "width": 160, "height": 120, "fps": 1, "format": "rgb24" } }
}
JSON
}
fw_config sim-pi "$T/sim-pi.key" > "$T/fw1.json"
fw_config sim-pi "$T/sim-pi.key" > "$T/fw2.json"
fw_config sim-pi "$T/other-pi.key" > "$T/fw3.json"

"$FW_BIN" run --config "$T/fw1.json" --duration 12 > "$T/fw1.log" 2>&1 &
FW_PIDS+=($!)
wait_for 20 grep -q "robot 'sim-pi' connected" "$T/host.log" || fail "robot never connected with its own key"

# A namesake holding the right key, and an impostor holding another robot's key.
"$FW_BIN" run --config "$T/fw2.json" --duration 4 > "$T/fw2.log" 2>&1 &
FW_PIDS+=($!)
"$FW_BIN" run --config "$T/fw3.json" --duration 4 > "$T/fw3.log" 2>&1 &
FW_PIDS+=($!)
wait_for 20 grep -q "robot name 'sim-pi' is already connected from 127.0.0.1:" "$T/host.log" ||
  fail "the namesake was not refused by name"
wait_for 20 grep -q "name_in_use" "$T/fw2.log" || fail "the namesake's client did not see name_in_use"
wait_for 20 grep -q "not signed with the key of robot 'sim-pi'" "$T/host.log" ||
  fail "a robot holding another robot's key was not refused"
wait "${FW_PIDS[1]}"; wait "${FW_PIDS[2]}"
[ "$(grep -c "robot 'sim-pi' connected" "$T/host.log")" -eq 1 ] || fail "the first robot was knocked off"

# Operators: the robot's key is refused, the operator key works.
"$HOST_BIN" task "put the red objects on the bottom shelf" --robot sim-pi --port "$PORT" \
  --operator-key-file "$T/sim-pi.key" >/dev/null 2>&1 && fail "a robot key opened an operator session"
"$HOST_BIN" task "put the red objects on the bottom shelf" --robot sim-pi --port "$PORT" \
  --operator-key-file "$T/operator.key" > "$T/task.out" 2>&1 || fail "grasp-host task: $(cat "$T/task.out")"
wait_for 20 grep -q "task .* started" "$T/fw1.log" || fail "the operator's task never reached the robot"

wait "${FW_PIDS[0]}"; RC=$?
[ "$RC" -eq 0 ] || fail "grasp-fw run exited $RC"
kill -TERM "$HOST_PID"; wait "$HOST_PID"; RC=$?; HOST_PID=""
[ "$RC" -eq 0 ] || fail "grasp-host serve exited $RC on SIGTERM"
echo "keys_test: ok"
