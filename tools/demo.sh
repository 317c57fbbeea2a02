#!/usr/bin/env bash
# The main job, called by `./grasp demo ["instruction"] [--out DIR] [--seed N]` after setup + build
# of the `host` preset (binaries in build/host/bin; GRASP_BIN overrides).
#   1. plans the instruction (default: the paper's example) with grasp-host plan;
#   2. if grasp-host serve and grasp-fw run --backend sim exist, starts both over loopback TCP
#      with the task and streams their logs for DAEMON_SECONDS of real time (a live link run;
#      the sort itself needs minutes of real time, so it is stopped there);
#   3. runs the task to completion in the in-process lockstep runner (grasp-bench demo: the same
#      firmware control, sim world, detector, similarity and planner code, on the sim clock) with
#      live progress (state, current target, similarity);
#   4. writes the report folder: goal.png, contact_sheet.png, final_shelf.png, metrics.json.
# The report always comes from step 3, and the script says so.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${GRASP_BIN:-$ROOT/build/host/bin}"
DAEMON_SECONDS="${DAEMON_SECONDS:-20}"

instruction="Place all the blue objects on the top shelf and the metal things on the bottom two shelves"
out="" seed=1
positional_done=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) if [ $positional_done -eq 0 ]; then instruction="$1"; positional_done=1; shift; else
         echo "demo: unexpected argument '$1'" >&2; exit 2; fi ;;
  esac
done
[ -n "$out" ] || out="$ROOT/report/$(date -u +%Y%m%dT%H%M%SZ)"
say() { printf '\033[1;32m[demo]\033[0m %s\n' "$*" >&2; }

for b in grasp-host grasp-bench; do
  [ -x "$BIN/$b" ] || { echo "demo: $BIN/$b not found (run ./grasp build host)" >&2; exit 1; }
done
start=$(date +%s)

say "1/4 planning: grasp-host plan \"$instruction\""
"$BIN/grasp-host" plan "$instruction"

# --- 2. the two daemons over loopback, if they have the verbs ---
daemons_ran=0
if [ -x "$BIN/grasp-fw" ] && "$BIN/grasp-host" serve --help >/dev/null 2>&1 &&
   "$BIN/grasp-fw" run --help >/dev/null 2>&1; then
  work="$(mktemp -d)"
  cleanup() {
    if [ -n "${host_pid:-}" ]; then kill "$host_pid" 2>/dev/null || true; fi
    if [ -n "${fw_pid:-}" ]; then kill "$fw_pid" 2>/dev/null || true; fi
    rm -rf "$work"
  }
  trap cleanup EXIT
  GRASP_LINK_PSK="$(openssl rand -hex 32)"
  export GRASP_LINK_PSK
  # Firmware config: the packaged default, pointed at loopback, with the sim calibration.
  "$BIN/grasp-bench" calibrate --out "$work/calibration.json" >/dev/null
  python3 - "$ROOT/deploy/config/firmware.json" "$work/calibration.json" "$work/firmware.json" <<'PY'
import json, sys
cfg = json.load(open(sys.argv[1]))
cfg["link"]["host"] = "127.0.0.1"
cfg["link"].pop("psk_file", None)
cfg["loop"]["lock_memory"] = False
cfg["calibration"] = json.load(open(sys.argv[2]))["calibration"]
json.dump(cfg, open(sys.argv[3], "w"), indent=2)
PY
  say "2/4 starting grasp-host serve and grasp-fw run --backend sim on 127.0.0.1 (live for ${DAEMON_SECONDS} s)"
  "$BIN/grasp-host" serve --bind 127.0.0.1 --port 0 --port-file "$work/port" --task "$instruction" \
      >"$work/host.log" 2>&1 &
  host_pid=$!
  for _ in $(seq 50); do [ -s "$work/port" ] && break; sleep 0.1; done
  if [ -s "$work/port" ]; then
    : >"$work/fw.log"
    "$BIN/grasp-fw" run --config "$work/firmware.json" --backend sim --host 127.0.0.1 \
        --port "$(cat "$work/port")" --duration "$DAEMON_SECONDS" >"$work/fw.log" 2>&1 &
    fw_pid=$!
    # Live logs of both daemons until grasp-fw exits (tail --pid ends with it).
    tail -n +1 -f --pid="$fw_pid" "$work/host.log" "$work/fw.log" 2>/dev/null |
      grep --line-buffered -v -e '^==>' -e '^$' | sed -u 's/^/    | /' >&2 || true
    if wait "$fw_pid"; then
      daemons_ran=1
      fw_pid=""
    else
      fw_status=$?
      fw_pid=""
      say "grasp-fw run exited with status $fw_status (log above)"
    fi
  else
    say "grasp-host serve did not start listening (log: $(tail -3 "$work/host.log" | tr '\n' ' '))"
  fi
  kill "$host_pid" 2>/dev/null || true
  wait "$host_pid" 2>/dev/null || true
  host_pid=""
  [ $daemons_ran -eq 1 ] && say "daemons ran the task live over loopback TCP for ${DAEMON_SECONDS} s of real time and were stopped there"
else
  say "2/4 grasp-host serve / grasp-fw run --backend sim are not available in $BIN: skipping the daemon run"
fi

# --- 3 + 4. the task to completion, in-process, and the report ---
say "3/4 running the task to completion in the in-process lockstep runner (sim clock, paper latency)"
dir="$("$BIN/grasp-bench" demo "$instruction" --seed "$seed" --out "$out")"
say "4/4 report: $dir"
for f in goal.png contact_sheet.png final_shelf.png metrics.json; do
  [ -f "$dir/$f" ] && printf '       %s\n' "$dir/$f" >&2
done
if [ $daemons_ran -eq 1 ]; then
  say "note: the report comes from the in-process runner (step 3), not from the daemon run (step 2)"
else
  say "note: the report comes from the in-process runner; the daemons did not run"
fi
say "done in $(( $(date +%s) - start )) s"
