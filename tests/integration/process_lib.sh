# Sourced by the process-level integration tests (daemons_test.sh, sim_task_test.sh):
#   T         a temporary directory, removed at exit;
#   HOST_PID  set it to a background grasp-host; it is killed at exit;
#   fail MSG  prints MSG and the tail of every *.log under $T, then exits 1;
#   wait_for SECONDS CMD...  polls CMD every 0.1 s, bounded (returns 1 on timeout).
T=$(mktemp -d)
HOST_PID=""
cleanup() {
  [ -n "$HOST_PID" ] && kill "$HOST_PID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  find "$T" -name '*.log' | sort | while read -r f; do echo "--- $f"; tail -60 "$f"; done
  exit 1
}
wait_for() {
  local until=$(( $(date +%s) + $1 )); shift
  while ! "$@"; do [ "$(date +%s)" -ge "$until" ] && return 1; sleep 0.1; done
}
