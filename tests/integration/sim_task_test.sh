#!/usr/bin/env bash
# A short end-to-end task over loopback, as ./grasp demo runs it: grasp-bench sim-config writes
# the matching configs, grasp-host serve --task --report --exit-after-task and grasp-fw run
# --backend sim (lockstep) run "Put the blue objects on the top shelf" for up to 40 s of
# simulated time, then grasp-bench score adds the ground truth. Checks: both daemons exit 0, the
# report folder is complete and consistent, the robot made progress (frames answered, the FSM
# left SEARCH), the sim's ground truth has every object, and a second run with the same seed
# gives the same trajectory (checkpoint hashes) over TCP. Every wait is bounded.
# usage: sim_task_test.sh GRASP_HOST GRASP_FW GRASP_BENCH
set -u
HOST_BIN=$1
FW_BIN=$2
BENCH_BIN=$3
# shellcheck source=process_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/process_lib.sh"
od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$T/psk"
"$BENCH_BIN" sim-config --out "$T/fw.json" --host-out "$T/host.json" || fail "sim-config"

run_task() {  # run_task DIR
  local d=$1
  mkdir -p "$d"
  "$HOST_BIN" serve --config "$T/host.json" --bind 127.0.0.1 --port 0 --port-file "$d/port" --psk-file "$T/psk" \
    --task "Put the blue objects on the top shelf" --report "$d/report" --exit-after-task > "$d/host.log" 2>&1 &
  HOST_PID=$!
  wait_for 30 test -s "$d/port" || fail "serve did not start listening"
  timeout 120 "$FW_BIN" run --config "$T/fw.json" --backend sim --port "$(cat "$d/port")" --psk-file "$T/psk" \
    --exit-when-done --task-time-limit 40 --sim-result "$d/sim_result.json" > "$d/fw.log" 2>&1
  local rc=$?
  [ $rc -eq 0 ] || fail "grasp-fw run exited $rc"
  # The host exits by itself after DONE; after the time limit it is stopped and writes the report.
  wait_for 2 bash -c "! kill -0 $HOST_PID 2>/dev/null" || kill "$HOST_PID"
  wait "$HOST_PID"; local hrc=$?
  HOST_PID=""
  [ $hrc -eq 0 ] || fail "grasp-host serve exited $hrc"
}

run_task "$T/a"
for f in goal.png contact_sheet.png final_shelf.png metrics.json; do
  [ -s "$T/a/report/$f" ] || fail "report file $f missing"
done
"$BENCH_BIN" score --metrics "$T/a/report/metrics.json" --sim-result "$T/a/sim_result.json" > "$T/a/score.txt" ||
  fail "score: $(cat "$T/a/score.txt")"
python3 - "$T/a/report/metrics.json" "$T/a/sim_result.json" <<'PY' || fail "report contents"
import json, sys
m = json.load(open(sys.argv[1])); s = json.load(open(sys.argv[2]))
assert m["instruction"] == "Put the blue objects on the top shelf", m["instruction"]
assert m["effector_frames"] > 50 and m["shelf_frames"] > 5, (m["effector_frames"], m["shelf_frames"])
states = {e["to"] for e in m["timeline"]}
assert states & {"ALIGN", "APPROACH", "GRASP"}, states  # it found something and went for it
assert len(s["objects"]) == 8, len(s["objects"])
g = m["ground_truth"]
assert g["objects_of_interest"] == 3, g  # blue cup, blue block, blue ball
assert 0 <= g["placed_correctly"] <= 3
assert s["sim_time_s"] >= 40.0 or m["done"], s["sim_time_s"]
assert len(s["trajectory_checkpoints"]) >= 4
PY

run_task "$T/b"
python3 - "$T/a/sim_result.json" "$T/b/sim_result.json" <<'PY' || fail "same seed, different trajectory"
import json, sys
a = json.load(open(sys.argv[1]))["trajectory_checkpoints"]; b = json.load(open(sys.argv[2]))["trajectory_checkpoints"]
n = min(len(a), len(b))
assert n >= 4, n
for i in range(n):
    assert a[i]["hash"] == b[i]["hash"], "checkpoint %d (t=%ss): %s vs %s" % (i, a[i]["t_s"], a[i]["hash"], b[i]["hash"])
PY
echo "sim task over loopback: OK ($(cat "$T/a/score.txt"))"
