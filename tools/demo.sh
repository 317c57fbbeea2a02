#!/usr/bin/env bash
# The main job, called by `./grasp demo ["instruction"] [--out DIR] [--seed N] [--realtime]
# [--time-limit S] [--in-process]` after setup + build of the `host` preset (binaries in
# build/host/bin; GRASP_BIN overrides).
#   1. plans the instruction (default: the paper's example) with grasp-host plan, on the sim
#      shelf's workspace layout (grasp-bench sim-config writes the matching configs);
#   2. starts grasp-host serve and grasp-fw run --backend sim over loopback TCP, authenticated
#      with a fresh key. The firmware steps the simulated world in lockstep with the host's
#      replies (faster than real time; --realtime paces it for watching);
#   3. runs the task to completion (the firmware reports DONE, or --time-limit simulated seconds
#      pass) with live progress from both daemons: FSM state, current target, similarity S;
#   4. the host writes the report folder (goal.png, contact_sheet.png, final_shelf.png,
#      metrics.json) and grasp-bench score adds the simulator's ground truth to metrics.json.
# --in-process runs the same task in grasp-bench's in-process runner instead (no sockets; the
# paper's emulated WiFi + GroundingDINO latency).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${GRASP_BIN:-$ROOT/build/host/bin}"

instruction="Place all the blue objects on the top shelf and the metal things on the bottom two shelves"
out="" seed=1 realtime=0 time_limit=300 in_process=0
positional_done=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --time-limit) time_limit="$2"; shift 2 ;;
    --realtime) realtime=1; shift ;;
    --in-process) in_process=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "demo: unknown option '$1'" >&2; exit 2 ;;
    *) if [ $positional_done -eq 0 ]; then instruction="$1"; positional_done=1; shift; else
         echo "demo: unexpected argument '$1'" >&2; exit 2; fi ;;
  esac
done
[ -n "$out" ] || out="$ROOT/report/$(date -u +%Y%m%dT%H%M%SZ)"
say() { printf '\033[1;32m[demo]\033[0m %s\n' "$*" >&2; }
start=$(date +%s)

for b in grasp-host grasp-fw grasp-bench; do
  [ -x "$BIN/$b" ] || { echo "demo: $BIN/$b not found (run ./grasp build host)" >&2; exit 1; }
done

if [ $in_process -eq 1 ]; then
  say "in-process lockstep runner (grasp-bench demo), paper latency"
  dir="$("$BIN/grasp-bench" demo "$instruction" --seed "$seed" --out "$out")"
  say "report: $dir ($(( $(date +%s) - start )) s)"
  exit 0
fi

work="$(mktemp -d)"
host_pid="" fw_pid=""
cleanup() {
  [ -n "$fw_pid" ] && kill "$fw_pid" 2>/dev/null || true
  [ -n "$host_pid" ] && kill "$host_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$out"

"$BIN/grasp-bench" sim-config --sim-seed "$seed" --out "$work/firmware.json" --host-out "$work/host.json"
say "1/4 planning: grasp-host plan \"$instruction\""
"$BIN/grasp-host" plan "$instruction" --config "$work/host.json"

GRASP_LINK_PSK="$(od -An -N32 -tx1 /dev/urandom | tr -d ' \n')"
export GRASP_LINK_PSK
pace="lockstep, faster than real time"
fw_flags=()
if [ $realtime -eq 1 ]; then pace="paced in real time"; fw_flags+=(--realtime); fi
say "2/4 starting grasp-host serve and grasp-fw run --backend sim on 127.0.0.1 ($pace)"
"$BIN/grasp-host" serve --config "$work/host.json" --bind 127.0.0.1 --port 0 --port-file "$work/port" \
    --task "$instruction" --report "$out" --exit-after-task --progress 2 >"$work/host.log" 2>&1 &
host_pid=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.05; done
[ -s "$work/port" ] || { tail -5 "$work/host.log" >&2; echo "demo: grasp-host serve did not start listening" >&2; exit 1; }

say "3/4 running the task (limit ${time_limit} s simulated): live progress from both daemons"
: >"$work/fw.log"
"$BIN/grasp-fw" run --config "$work/firmware.json" --backend sim --port "$(cat "$work/port")" \
    --exit-when-done --task-time-limit "$time_limit" --sim-result "$out/sim_result.json" "${fw_flags[@]}" \
    >"$work/fw.log" 2>&1 &
fw_pid=$!
# Progress: the host's per-2 s summary (state, target, S, placed) and the firmware's FSM changes.
tail -n +1 -f --pid="$fw_pid" "$work/host.log" "$work/fw.log" 2>/dev/null |
  grep --line-buffered -E 'progress:|task|report|error|warn' | grep --line-buffered -v '^==>' |
  sed -u -E 's/^\[[^]]*\] //; s/^/    | /' >&2 || true
fw_status=0
wait "$fw_pid" || fw_status=$?
fw_pid=""
[ $fw_status -eq 0 ] || { tail -20 "$work/fw.log" >&2; echo "demo: grasp-fw run exited with status $fw_status" >&2; exit 1; }
# The host exits by itself when the robot reported DONE; after a time limit it is told to stop
# (it writes the report on the way out).
for _ in $(seq 40); do kill -0 "$host_pid" 2>/dev/null || break; sleep 0.05; done
kill "$host_pid" 2>/dev/null || true
wait "$host_pid" || true
host_pid=""
cp "$work/host.log" "$out/host.log"; cp "$work/fw.log" "$out/firmware.log"
[ -f "$out/metrics.json" ] || { tail -20 "$out/host.log" >&2; echo "demo: the host wrote no report" >&2; exit 1; }

say "4/4 report: $out"
"$BIN/grasp-bench" score --metrics "$out/metrics.json" --sim-result "$out/sim_result.json" | sed 's/^/       ground truth: /' >&2
python3 - "$out/metrics.json" <<'PY' >&2 || true
import json, sys
m = json.load(open(sys.argv[1]))
g = m.get("ground_truth", {})
print("       final state %s, %d placed by the robot, S %.2f, placement check %s, %s s simulated" % (
    m.get("final_state"), m.get("placed_by_fsm", 0), m.get("similarity_final", 0.0),
    "passed" if m.get("placement_check") else "failed", round(g.get("sim_time_s", 0.0))))
PY
for f in goal.png contact_sheet.png final_shelf.png metrics.json sim_result.json; do
  [ -f "$out/$f" ] && printf '       %s\n' "$out/$f" >&2
done
say "done in $(( $(date +%s) - start )) s"
