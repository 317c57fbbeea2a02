#!/usr/bin/env bash
# docs/CONFIG.md documents every config key, and no key that is gone: the keys come from the
# daemons' own `check-config` output, which prints every key of the effective config. The
# documented defaults are compared with check-config's output for an empty file.
#   grasp-fw:   the system test's sim config (defaults for most sections) and `grasp-bench
#               sim-config` (a calibration, search stations, a second camera);
#   grasp-host: the planner workspace `sim-config` writes (shelf bands) and
#               fixtures/host-all-keys.json, which sets every gdino and planner key (check-config
#               prints those sections as given, after checking them with the strict reader, so a
#               key missing from the fixture is not seen; add new gdino/planner keys there).
# Usage: config_doc_test.sh GRASP_FW GRASP_HOST GRASP_BENCH SOURCE_DIR
set -euo pipefail
fw=$1 host=$2 bench=$3 src=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A key for check-config to resolve (never printed); 64 hex digits = 32 bytes.
export GRASP_LINK_PSK=0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
unset SPDLOG_LEVEL GRASP_LLM_URL GRASP_LLM_MODEL OPENAI_API_KEY

"$bench" sim-config --out "$tmp/sim-fw.json" --host-out "$tmp/sim-host.json" >/dev/null
"$fw" check-config "$src/tests/system/fixtures/firmware-sim.json" >"$tmp/fw-fixture.out"
"$fw" check-config "$tmp/sim-fw.json" >"$tmp/fw-sim.out"
# The defaults, for the documented defaults: an empty config file for each.
echo '{}' >"$tmp/empty.json"
"$fw" check-config "$tmp/empty.json" >"$tmp/fw-defaults.out"
"$host" check-config "$tmp/empty.json" >"$tmp/host-defaults.out"

: >"$tmp/model.pt"
: >"$tmp/vocab.txt"
sed -e "s#@MODEL@#$tmp/model.pt#" -e "s#@VOCAB@#$tmp/vocab.txt#" \
  "$src/tests/integration/fixtures/host-all-keys.json" >"$tmp/host-all-keys.json"
"$host" check-config "$tmp/host-all-keys.json" >"$tmp/host-all.out"
"$host" check-config "$tmp/sim-host.json" >"$tmp/host-sim.out"

python3 "$src/tests/integration/config_doc_check.py" "$src/docs/CONFIG.md" \
  --fw "$tmp/fw-fixture.out" "$tmp/fw-sim.out" --host "$tmp/host-all.out" "$tmp/host-sim.out" \
  --fw-defaults "$tmp/fw-defaults.out" --host-defaults "$tmp/host-defaults.out"
