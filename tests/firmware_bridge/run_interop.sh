#!/bin/bash
# CTest driver of the node-mavlink interoperability tests:
#   run_interop.sh INTEROP_TOOL CAPSULE NODE_DIR WORK_DIR
# Installs the pinned node-mavlink (package-lock.json) with `npm ci` when it is not
# installed yet, runs node/interop.js, then node/gcs.js against `capsule vehicle`
# (unsigned and signed). Exits 77 (skipped) with the reason when node or npm is missing.
set -u
tool=$1 capsule=$2 node_dir=$3 work=$4
command -v node >/dev/null || { echo "SKIPPED: node is not installed"; exit 77; }
command -v npm >/dev/null || { echo "SKIPPED: npm is not installed"; exit 77; }
if [ ! -f "$node_dir/node_modules/node-mavlink/package.json" ]; then
  (cd "$node_dir" && npm ci --no-audit --no-fund) || { echo "SKIPPED: npm ci failed (registry unreachable?)"; exit 77; }
fi
mkdir -p "$work"
status=0
node "$node_dir/interop.js" "$tool" || status=1

# Starts `capsule vehicle` on an OS-chosen port; prints the port.
start_vehicle() {
  local log=$1; shift
  "$capsule" vehicle --udp 127.0.0.1:0 --duration 60 "$@" 2>"$log" >/dev/null &
  vehicle_pid=$!
  for _ in $(seq 1 100); do
    port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$log")
    [ -n "$port" ] && return 0
    sleep 0.05
  done
  echo "FAIL: capsule vehicle did not start: $(cat "$log")"
  return 1
}

if start_vehicle "$work/vehicle.log"; then
  timeout 60 node "$node_dir/gcs.js" "$port" 300 || status=1
  kill "$vehicle_pid"; wait "$vehicle_pid" 2>/dev/null
else
  status=1
fi
echo "capsule interop key" > "$work/key.txt"
if start_vehicle "$work/vehicle_signed.log" --signing-key "$work/key.txt"; then
  timeout 60 node "$node_dir/gcs.js" "$port" 100 "capsule interop key" || status=1
  kill "$vehicle_pid"; wait "$vehicle_pid" 2>/dev/null
else
  status=1
fi
exit $status
