#!/usr/bin/env bash
# `grasp-fw check-config FILE` as a user runs it on the file the service loads:
#   exit 0 and the effective config on stdout for the shipped configs;
#   exit 2 and one stderr line per faulty section, naming the file and the key, otherwise.
# usage: check_config_cli_test.sh GRASP_FW SOURCE_DIR
set -uo pipefail
FW="$1"; SRC="$2"
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; for f in "$T"/*.out "$T"/*.err; do [ -s "$f" ] && { echo "--- $f"; cat "$f"; }; done; exit 1; }
# The shipped files name /etc/grasp/psk (made by the package's postinst); here a key of our own.
echo 00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff > "$T/psk"
unset GRASP_LINK_PSK

check() {  # check NAME EXPECTED_RC ARGS... -> $T/NAME.out, $T/NAME.err
  local name="$1" want="$2"; shift 2
  "$FW" check-config "$@" >"$T/$name.out" 2>"$T/$name.err"
  local rc=$?
  [ "$rc" -eq "$want" ] || fail "$name: exit $rc, want $want"
}

# The example is a calibrated robot's file; the deploy file (installed as /etc/grasp/firmware.json)
# has no calibration yet, so it passes for the sim and is refused for its pca9685 servos
# (calibrate_cli_test.sh checks those messages and the way out).
check shipped 0 "$SRC/firmware/app/example_config.json" --psk-file "$T/psk"
grep -q '"backend": "pca9685"' "$T/shipped.out" || fail "example: effective config lacks servo.backend"
for args in "$SRC/firmware/app/example_config.json" "$SRC/deploy/config/firmware.json --backend sim"; do
  # shellcheck disable=SC2086
  check shipped 0 $args --psk-file "$T/psk"
  grep -q '"robot_name": "[A-Za-z0-9._-]\{1,64\}"' "$T/shipped.out" || fail "$args: effective config lacks link.robot_name"
  grep -qi 'psk_hex\|00112233' "$T/shipped.out" && fail "$args: effective config shows the key"
done
check uncalibrated 2 "$SRC/deploy/config/firmware.json" --psk-file "$T/psk"
grep -q "firmware.json: 2 error(s)" "$T/uncalibrated.err" || fail "deploy config: not refused for want of calibration"
# The environment's key works as it does for `run`.
GRASP_LINK_PSK=$(cat "$T/psk") check env 0 "$SRC/firmware/app/example_config.json"

# A bad value in each daemon section and in a grasp-fw section, all reported at once.
cat > "$T/bad.json" <<'JSON'
{ "link": { "port": 0, "psk_file": "PSK" },
  "run": { "telemetry_period_ms": 5 },
  "calibration": { "shelf_to_gantry": [[1, 0, 0], [0, 1, 0], [0, 0]] },
  "loop": { "rate_hz": 2000 } }
JSON
sed -i "s|PSK|$T/psk|" "$T/bad.json"
check bad 2 "$T/bad.json"
for want in "bad.json: link.port: must be in \[1, 65535\], got 0" \
            "bad.json: run.telemetry_period_ms: must be in \[20, 60000\], got 5" \
            "bad.json: calibration.shelf_to_gantry\[2\]: must be an array of 3 numbers, got \[0,0\]" \
            "bad.json: loop.rate_hz: must be in \[1, 1000\], got 2000" \
            "bad.json: 4 error(s)"; do
  grep -q "$want" "$T/bad.err" || fail "bad.json: no '$want' on stderr"
done
[ -s "$T/bad.out" ] && fail "bad.json: printed a config although it is invalid"

# Unknown keys, at the top and inside a daemon section.
printf '{ "link": { "allow_unsigned": true, "prot": 7700 }, "runn": {} }\n' > "$T/unknown.json"
check unknown 2 "$T/unknown.json"
grep -q "link.prot: unknown key (allowed: host, port, " "$T/unknown.err" || fail "unknown.json: link.prot not named"
grep -q "runn: unknown key (allowed: link, run, calibration, " "$T/unknown.err" || fail "unknown.json: runn not named"

# No key at all: a config error naming the key, as `run` refuses to start without one.
printf '{ "link": { "host": "10.0.0.2" } }\n' > "$T/nokey.json"
check nokey 2 "$T/nokey.json"
grep -q "link.psk_hex: a pre-shared key is required" "$T/nokey.err" || fail "nokey.json: the missing key is not named"

# A file that is not there or not JSON; a missing argument is a usage error (exit 2 too).
check absent 2 "$T/absent.json"
grep -q "absent.json: cannot read the file" "$T/absent.err" || fail "absent.json: not named"
printf '{ nope' > "$T/broken.json"
check broken 2 "$T/broken.json"
grep -q "broken.json: not valid JSON" "$T/broken.err" || fail "broken.json: not named"
check noarg 2
grep -q "file is required" "$T/noarg.err" || fail "check-config without FILE: no usage message"
echo "check-config CLI: all checks passed"
