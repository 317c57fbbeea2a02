#!/usr/bin/env bash
# Measures `./grasp demo` on a fresh Debian 12 minbase (no compiler, git or cmake): a copy of the
# cached minbase root (make_root.sh), the committed tree (git archive HEAD) in /src, and
# `./grasp demo` run there with systemd-nspawn, with this machine's network for apt.
# Prints the seconds to the task's start ("1/4 planning") and to the end. Not part of
# `./grasp test` (it downloads the demo's packages each time); the README quotes its figures.
# usage: fresh_demo.sh [CACHE_DIR]   (default build/system)
set -euo pipefail
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
CACHE=${1:-$SRC/build/system}
[ "$(id -u)" -eq 0 ] || { echo "fresh_demo.sh: needs root (systemd-nspawn)" >&2; exit 1; }
BASE=$(bash "$SRC/tests/system/make_root.sh" "$CACHE")
R="$CACHE/fresh-demo"
rm -rf "$R" && cp -a "$BASE" "$R"
trap 'rm -rf "$R"' EXIT
mkdir -p "$R/src"
git -C "$SRC" archive HEAD | tar -x -C "$R/src"
nproc_here=$(nproc)
echo "fresh_demo: ./grasp demo in a fresh minbase root ($nproc_here cores)" >&2
start=$(date +%s)
systemd-nspawn -q -D "$R" -M grasp-fresh-demo --register=no --keep-unit --pipe --chdir=/src \
  env GRASP_JOBS="$nproc_here" ./grasp demo 2>&1 | while IFS= read -r line; do
    now=$(($(date +%s) - start))
    printf '[%4d s] %s\n' "$now" "$line"
  done | tee "$CACHE/fresh-demo.log"
rc=${PIPESTATUS[0]}
task_start=$(grep -m1 '1/4 planning' "$CACHE/fresh-demo.log" | sed -E 's/^\[ *([0-9]+) s\].*/\1/' || true)
end=$(($(date +%s) - start))
echo "fresh_demo: exit $rc; task began after ${task_start:-?} s; whole run ${end} s (log: $CACHE/fresh-demo.log)"
exit "$rc"
