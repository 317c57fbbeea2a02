#!/usr/bin/env bash
# grasp-bench calibrate and grasp-fw calibrate-shelf run the same fit: on the simulator's detected
# markers (--points-out -> --points) and on its ArUco board view (--board -> --image/--board) the
# firmware verb reports the very figures the bench printed.
# usage: calibrate_cli_test.sh GRASP_BENCH GRASP_FW SOURCE_DIR
set -uo pipefail
BENCH="$1"; FW="$2"; SRC="$3"
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; for f in "$T"/*.out "$T"/*.err; do [ -s "$f" ] && { echo "--- $f"; cat "$f"; }; done; exit 1; }
cp "$SRC/deploy/config/firmware.json" "$T/fw.json"
figures() { grep -E "^shelf fit:|rejected|reprojection error over the inliers" "$1"; }

"$BENCH" calibrate --points-out "$T/points.jsonl" --out "$T/bench_cal.json" >"$T/bench.out" 2>"$T/bench.err" \
  || fail "grasp-bench calibrate failed"
"$FW" calibrate-shelf "$T/fw.json" --points "$T/points.jsonl" --ransac-threshold-mm 20 --out "$T/fw_cal.json" \
  >"$T/fw.out" 2>"$T/fw.err" || fail "grasp-fw calibrate-shelf --points failed"
[ "$(figures "$T/bench.out")" = "$(figures "$T/fw.out")" ] || fail "points: the figures differ"

if "$BENCH" calibrate --board "$T/view.png" --out "$T/board_cal.json" >"$T/board.out" 2>"$T/board.err"; then
  "$FW" calibrate-shelf "$T/fw.json" --image "$T/view.png" --board "$T/view.png.board.json" --ransac-threshold-mm 20 \
    >"$T/fwboard.out" 2>"$T/fwboard.err" || fail "grasp-fw calibrate-shelf --image --board failed"
  grep -q "board: 16 of 16 markers found" "$T/fwboard.out" || fail "board: not every marker found"
  [ "$(figures "$T/board.out")" = "$(figures "$T/fwboard.out")" ] || fail "board: the figures differ"
else
  grep -q "marker-board calibration unavailable" "$T/board.err" || fail "board: failed without naming why"
fi
echo "calibrate CLI (bench vs firmware): all checks passed"
