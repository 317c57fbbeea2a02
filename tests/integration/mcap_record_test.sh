#!/usr/bin/env bash
# grasp-host serve --record over a sim session, read back by @mcap/core (Foxglove's reader, run
# with node): one file for the session; the 9 channels with their schemas; the counts from the
# summary, from the indexes and from a CRC-checked stream read equal each other and what was
# sent (the recorder's and the link's counters in the host log); a truncated copy still gives its
# complete chunks; grasp-host replay finds the recorded detections again, and grasp-fw's replay
# camera opens the file. @mcap/core is installed into BUILD/node on first use (npm registry).
# usage: mcap_record_test.sh GRASP_HOST GRASP_FW GRASP_BENCH BUILD_DIR
set -u
HOST_BIN=$1
FW_BIN=$2
BENCH_BIN=$3
BUILD_DIR=$4
HERE="$(dirname "${BASH_SOURCE[0]}")"
# shellcheck source=process_lib.sh
source "$HERE/process_lib.sh"

command -v node >/dev/null || fail "node is not installed (./grasp setup installs nodejs and npm)"
NODE_DIR="$BUILD_DIR/node"
if [ ! -f "$NODE_DIR/node_modules/@mcap/core/package.json" ]; then
  command -v npm >/dev/null || fail "npm is not installed (./grasp setup installs it)"
  mkdir -p "$NODE_DIR"
  npm install --no-audit --no-fund --prefix "$NODE_DIR" @mcap/core@2 > "$T/npm.log" 2>&1 || fail "npm install @mcap/core"
fi

od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$T/psk"
"$BENCH_BIN" sim-config --out "$T/fw.json" --host-out "$T/host.json" || fail "sim-config"
"$HOST_BIN" serve --config "$T/host.json" --bind 127.0.0.1 --port 0 --port-file "$T/port" --psk-file "$T/psk" \
  --task "Put the blue objects on the top shelf" --record "$T/rec" --exit-after-task > "$T/host.log" 2>&1 &
HOST_PID=$!
wait_for 30 test -s "$T/port" || fail "serve did not start listening"
timeout 120 "$FW_BIN" run --config "$T/fw.json" --backend sim --port "$(cat "$T/port")" --psk-file "$T/psk" \
  --exit-when-done --task-time-limit 12 > "$T/fw.log" 2>&1
rc=$?
[ $rc -eq 0 ] || fail "grasp-fw run exited $rc"
wait_for 5 bash -c "! kill -0 $HOST_PID 2>/dev/null" || kill "$HOST_PID"
wait "$HOST_PID"; hrc=$?
HOST_PID=""
[ $hrc -eq 0 ] || fail "grasp-host serve exited $hrc"

shopt -s nullglob
files=("$T"/rec/*.mcap)
[ ${#files[@]} -eq 1 ] || fail "expected one recording, got ${#files[@]}: ${files[*]}"
FILE=${files[0]}
node "$HERE/mcap_read.mjs" "$NODE_DIR" "$FILE" > "$T/read.json" 2> "$T/node.log" || fail "@mcap/core: $(cat "$T/node.log")"
size=$(stat -c %s "$FILE")
node "$HERE/mcap_read.mjs" "$NODE_DIR" "$FILE" --truncate $((size * 2 / 3)) > "$T/cut.json" 2>> "$T/node.log" ||
  fail "@mcap/core on a truncated copy: $(cat "$T/node.log")"

python3 - "$T/read.json" "$T/cut.json" "$T/host.log" "$FILE" <<'PY' || fail "recording contents"
import json, re, sys, os
r = json.load(open(sys.argv[1])); cut = json.load(open(sys.argv[2])); log = open(sys.argv[3]).read()
ix, st = r["indexed"], r["stream"]
want = {"/effector/image": "foxglove.CompressedImage", "/shelf/image": "foxglove.CompressedImage",
        "/effector/annotations": "foxglove.ImageAnnotations", "/shelf/annotations": "foxglove.ImageAnnotations",
        "/effector/detections": "grasp.Detections", "/shelf/detections": "grasp.Detections",
        "/telemetry": "grasp.Telemetry", "/task": "grasp.Task", "/session": "grasp.Session"}
got = {c["topic"]: c["schema"] for c in ix["channels"]}
assert got == want, got
assert all(c["message_encoding"] == "json" for c in ix["channels"])
assert {s["encoding"] for s in ix["schemas"]} == {"jsonschema"}, ix["schemas"]
assert ix["library"] == "grasp-host", ix["library"]
assert st["footer"] and st["done"], st
counts = ix["summary_counts"]
assert counts == ix["read_counts"] == st["counts"], (counts, ix["read_counts"], st["counts"])
assert ix["message_count"] == sum(counts.values()), ix["message_count"]
assert ix["log_time_ordered"]
m = re.search(r"record: robot '[^']+': wrote (\S+): (\d+) frames, (\d+) telemetry, (\d+) tasks", log)
assert m, "no 'record: ... wrote' line in the host log"
assert os.path.basename(m.group(1)) == os.path.basename(sys.argv[4]), m.group(1)
frames, telemetry, tasks = int(m.group(2)), int(m.group(3)), int(m.group(4))
link = re.search(r"link: (\d+) frames received, (\d+) processed \((\d+) after their session closed\), (\d+) dropped, (\d+) telemetry, (\d+) tasks sent", log)
assert link, "no 'link: ...' counters line in the host log"
# A frame whose inference ends after its session closed gets no reply and is not recorded.
processed = int(link.group(2)) - int(link.group(3))
link_telemetry, tasks_sent = int(link.group(5)), int(link.group(6))
rec = re.search(r"record: (\d+) files \((\d+) finalised\), (\d+) frames, (\d+) telemetry, (\d+) tasks, (\d+) dropped, (\d+) lost, (\d+) write errors", log)
assert rec and rec.group(1) == rec.group(2) == "1" and rec.group(6) == rec.group(7) == rec.group(8) == "0", rec and rec.groups()
images = counts.get("/effector/image", 0) + counts.get("/shelf/image", 0)
assert images == frames == processed > 20, (images, frames, processed)
for cam in ("effector", "shelf"):
    n = counts.get("/%s/image" % cam, 0)
    assert counts.get("/%s/annotations" % cam, 0) == n == counts.get("/%s/detections" % cam, 0), (cam, counts)
assert counts["/telemetry"] == telemetry == link_telemetry > 0, (counts["/telemetry"], telemetry, link_telemetry)
assert counts["/task"] == tasks == tasks_sent == 1, (counts["/task"], tasks, tasks_sent)
assert counts["/session"] == 2, counts["/session"]
c = cut["stream"]
assert not c["footer"], c
n_cut = sum(c["counts"].values())
assert 0 < n_cut < sum(counts.values()), (n_cut, counts)
print("recorded %d frames, %d telemetry; the truncated copy gives %d of %d messages" % (frames, telemetry, n_cut, sum(counts.values())))
PY
# Replay: the same (deterministic) embedded detector on the recorded frames finds exactly what was recorded.
"$HOST_BIN" replay "$FILE" --png "$T/png" > "$T/replay.log" 2>&1 || fail "grasp-host replay exited $?"
python3 - "$T/read.json" "$T/replay.log" <<'PY' || fail "replay summary"
import json, re, sys
counts = json.load(open(sys.argv[1]))["indexed"]["summary_counts"]
log = open(sys.argv[2]).read()
m = re.search(r"summary: (\d+) frames \((\d+) effector, (\d+) shelf\), (\d+) the same; detections recorded (\d+), "
              r"replayed (\d+): (\d+) matched, (\d+) missing, (\d+) extra", log)
assert m, log[-2000:]
frames, eff, shelf, same, rec, rep, matched, missing, extra = map(int, m.groups())
assert eff == counts["/effector/image"] and shelf == counts.get("/shelf/image", 0), (m.groups(), counts)
assert frames == same == eff + shelf, m.groups()
assert rec == rep == matched > 0 and missing == extra == 0, m.groups()
assert len(re.findall(r"^frame \d+ (effector|shelf) t=", log, re.M)) == frames
PY
# The firmware's replay camera opens the recording, each camera on its own topic.
python3 - "$T/fw.json" "$FILE" "$T/fw_replay.json" <<'PY' || fail "fw replay config"
import json, sys
c = json.load(open(sys.argv[1]))
for cam in c["cameras"].values(): cam["replay_dir"] = sys.argv[2]
json.dump(c, open(sys.argv[3], "w"))
PY
"$FW_BIN" probe "$T/fw_replay.json" --backend replay --psk-file "$T/psk" > "$T/probe.log" 2>&1
grep -q "camera effector: ok, replay .*\.mcap, 640x480" "$T/probe.log" || fail "grasp-fw probe --backend replay: $(cat "$T/probe.log")"
grep -q "camera shelf: ok, replay .*\.mcap" "$T/probe.log" || fail "grasp-fw probe --backend replay (shelf)"
echo "mcap recording read by @mcap/core, replayed, and played by the replay camera: OK"
