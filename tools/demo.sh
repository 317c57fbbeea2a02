#!/usr/bin/env bash
# The main job, called by `./grasp demo` after setup + build.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/host/bin"
instruction="${1:-Place all the blue objects on the top shelf and the metal things on the bottom two shelves}"
echo "[demo] grasp-host plan \"$instruction\""
"$BIN/grasp-host" plan "$instruction"
