#!/usr/bin/env bash
# The bring-up sequence as a user runs it, on the sim servo backend: the shipped config is refused
# for the servos until both calibrations are in it; jog (pulses printed, limits clamped, poses
# recorded) -> calibrate-servos --merge -> calibrate-shelf --points --merge -> check-config passes.
# usage: calibrate_cli_test.sh GRASP_FW SOURCE_DIR
set -uo pipefail
FW="$1"; SRC="$2"
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; for f in "$T"/*.out "$T"/*.err; do [ -s "$f" ] && { echo "--- $f"; cat "$f"; }; done; exit 1; }
echo 00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff > "$T/psk"
unset GRASP_LINK_PSK
cp "$SRC/deploy/config/firmware.json" "$T/fw.json"
CFG="$T/fw.json"

run() {  # run NAME EXPECTED_RC ARGS... -> $T/NAME.out, $T/NAME.err
  local name="$1" want="$2"; shift 2
  "$FW" "$@" >"$T/$name.out" 2>"$T/$name.err"
  local rc=$?
  [ "$rc" -eq "$want" ] || fail "$name: exit $rc, want $want"
}
has() { grep -qF -- "$2" "$T/$1" || fail "$1: no '$2'"; }

# 1. Fresh install: refused for the servos, with the commands that fix it; fine for the sim.
run fresh 2 check-config "$CFG" --psk-file "$T/psk"
has fresh.err "$CFG: control.arm.actuators: missing: the servo calibration is required to drive the pca9685 servos (make it with: grasp-fw calibrate-servos $CFG --merge)"
has fresh.err "$CFG: calibration: missing: the shelf calibration is required to drive the pca9685 servos (make it with: grasp-fw calibrate-shelf $CFG --points POINTS --merge)"
has fresh.err "$CFG: 2 error(s)"
run fresh_sim 0 check-config "$CFG" --psk-file "$T/psk" --backend sim

# 2. Jog from a script: pulses after every move, a target past the limit clamped, a pose recorded.
cat > "$T/moves.txt" <<'MOVES'
x+ 5
z- 1000   # past the bottom
claw+
record left-top
MOVES
run jog 0 jog "$CFG" --backend sim --script "$T/moves.txt" --record "$T/poses.jsonl"
has jog.out "jog: servo sim (7 channels) at the home pose"
has jog.out "  -> x 305.0 mm (3 ticks)"
has jog.out "  pulses_us base_yaw=1500 wrist_a=1500 wrist_b=1500 gantry_x=1517 gantry_y=1250 gantry_z=1567 claw=1000"
has jog.out "  -> z 0.0 mm (20"
has jog.out "gantry_z_m clamped to its min 0"
has jog.out "gantry_z=500 claw=1100"
has jog.out "  recorded left-top -> $T/poses.jsonl"
grep -q '"label":"left-top","pose":{"claw":0.1,"gantry_x_m":0.305,"gantry_y_m":0.2,"gantry_z_m":0.0' "$T/poses.jsonl" \
  || fail "poses.jsonl: $(cat "$T/poses.jsonl")"
printf 'x+ 5\nfly\nx+ 5\n' > "$T/bad.txt"
run jog_bad 2 jog "$CFG" --backend sim --script "$T/bad.txt"
has jog_bad.err "$T/bad.txt:2: unknown command \"fly\" (try: help)"

# 3. Servo calibration merged into the file: only the shelf calibration is missing then.
cat > "$T/servos.txt" <<'SERVOS'
ch gantry_x
= 520
mark min
mark neutral
= 2480
mark max
ch claw
reverse
SERVOS
run servos 0 calibrate-servos "$CFG" --backend sim --script "$T/servos.txt" --merge
has servos.out "  ch 3 gantry_x: min = 520 us"
has servos.out "  ch 6 claw: direction reversed"
has servos.out "merged control.arm.actuators into $CFG (previous file: $CFG.bak)"
[ -f "$CFG.bak" ] || fail "no $CFG.bak"
run half 2 check-config "$CFG" --psk-file "$T/psk"
grep -q "control.arm.actuators" "$T/half.err" && fail "half: the servo calibration is still reported missing"
has half.err "$CFG: calibration: missing: "

# 4. Shelf calibration from jogged points (an affine shelf view: u = 100 + 1000 x, v = 700 - 800 z
#    pixels in the 1280x720 shelf camera), one of them marked 50 px off.
pt() { echo "{\"label\": \"$1\", \"pose\": {\"gantry_x_m\": $2, \"gantry_y_m\": 0.35, \"gantry_z_m\": $3}, \"pixel\": [$4, $5]}"; }
{ pt a 0.1 0.3 200 460; pt b 0.3 0.3 400 460; pt c 0.5 0.3 600 460
  pt d 0.1 0.6 200 220; pt e 0.3 0.6 400 220; pt f 0.5 0.6 600 220
  pt g 0.3 0.45 450 340; } > "$T/points.jsonl"
run shelf 0 calibrate-shelf "$CFG" --points "$T/points.jsonl" --merge
has shelf.out "points: 7 from $T/points.jsonl (image 1280x720, gantry_y_m = 350.0 mm)"
if grep -q "RANSAC" "$T/shelf.out"; then
  has shelf.out "shelf fit: RANSAC (cv::findHomography), 6 of 7 points inliers"
  has shelf.out "  rejected g: 50.0 mm from the fit"
  has shelf.out "  reprojection error over the inliers: rms 0.00 mm, max 0.00 mm"
else
  has shelf.out "note: no outlier rejection: this grasp-fw was built without OpenCV's calib3d"
fi
has shelf.out "merged calibration into $CFG"
run done 0 check-config "$CFG" --psk-file "$T/psk"
has done.out '"fixed_m": 0.35'

# Usage errors name what is wrong.
run shelf_none 2 calibrate-shelf "$CFG"
has shelf_none.err "calibrate-shelf: give either --points FILE or both --image SNAPSHOT and --board FILE"
echo "calibration CLI: all checks passed"
