# Shell helpers of the CTest command-line drivers (sourced, not run):
#   check NAME EXPR            counts EXPR's outcome in passed/fail, prints NAME if it failed
#   start_vehicle CAPSULE LOG ARGS...
#                              runs `CAPSULE vehicle --udp 127.0.0.1:0 ARGS...` in the
#                              background (stdout to the caller's redirection of this
#                              function, stderr to LOG) and sets vehicle_pid and
#                              vehicle_port (empty when it did not listen within 60 s:
#                              a vehicle with a map builds its ground first, slowly on
#                              a machine shared with other jobs)
#   wait_for_line FILE PATTERN SECONDS
#                              waits until a line of FILE matches PATTERN (0) or
#                              SECONDS have passed (1), looking every 0.05 s
#   refused NAME PATTERN ARGS...
#                              `$capsule ARGS` exits 2 and its stderr (kept in
#                              $out/NAME.err) matches PATTERN; `timeout` (300 s) only
#                              stops a command that would run on, the failure tested
fail=0 passed=0
check() { if eval "$2"; then passed=$((passed + 1)); else fail=$((fail + 1)); echo "FAIL: $1"; fi; }

start_vehicle() {
  local capsule=$1 log=$2
  shift 2
  rm -f "$log"  # not a stale "listening" line from an earlier run
  "$capsule" vehicle --udp 127.0.0.1:0 "$@" 2>"$log" &
  vehicle_pid=$!
  vehicle_port=""
  wait_for_line "$log" 'listening on 127\.0\.0\.1:[0-9]' 60 &&
    vehicle_port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$log")
}

wait_for_line() {
  local file=$1 pattern=$2 end=$((SECONDS + $3))
  while [ $SECONDS -lt $end ]; do
    grep -q -- "$pattern" "$file" 2>/dev/null && return 0
    sleep 0.05
  done
  grep -q -- "$pattern" "$file" 2>/dev/null
}

refused() {
  local name=$1 pattern=$2
  shift 2
  local err="$out/$name.err" rc
  timeout 300 "$capsule" "$@" >/dev/null 2>"$err" </dev/null
  rc=$?
  check "$name: exit 2 (got $rc)" '[ "$rc" -eq 2 ]'
  check "$name: message /$pattern/ ($(head -c 300 "$err"))" 'grep -q -- "$pattern" "$err"'
}
