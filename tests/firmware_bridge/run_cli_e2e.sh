#!/bin/bash
# CTest driver of the command line: `capsule vehicle` (kinematic backend, then the
# closed-loop simulator) and `capsule stream` / `capsule upload` on loopback with the
# hand-written trajectory,
# then a sequence breaking the limits (exit 2, the setpoint named) and a missing
# vehicle (exit 1).   run_cli_e2e.sh CAPSULE DATA_DIR WORK_DIR
set -u
capsule=$1 data=$2 work=$3
mkdir -p "$work"
fail=0 passed=0
check() { if eval "$2"; then passed=$((passed + 1)); else fail=$((fail + 1)); echo "FAIL: $1"; fi; }

# start_vehicle BACKEND NAME: runs `capsule vehicle` in the background on a port the OS
# picks, writing NAME.json / NAME.log; sets vehicle_pid and vehicle_port (empty if it
# did not start within 5 s).
start_vehicle() {
  "$capsule" vehicle --udp 127.0.0.1:0 --backend "$1" --duration 30 --json \
    >"$work/$2.json" 2>"$work/$2.log" &
  vehicle_pid=$!
  vehicle_port=""
  for _ in $(seq 1 100); do
    vehicle_port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/$2.log")
    [ -n "$vehicle_port" ] && break
    sleep 0.05
  done
}

start_vehicle kinematic vehicle
pid=$vehicle_pid port=$vehicle_port
check "vehicle started" '[ -n "$port" ]'

"$capsule" stream --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port \
  --prestream 0.2 --json >"$work/stream.json" 2>"$work/stream.log"
check "stream exits 0" '[ $? -eq 0 ]'
check "stream completed, all acknowledged" \
  'python3 -c "import json,sys; j=json.load(open(\"$work/stream.json\")); sys.exit(0 if j[\"status\"]==\"completed\" and j[\"sent\"]==120 and j[\"acknowledged\"]==120 and j[\"tracking_max_m\"]<0.05 else 1)"'
check "progress lines on stderr" 'grep -q "acknowledged" "$work/stream.log"'

"$capsule" upload --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port --json \
  >"$work/upload.json" 2>"$work/upload.log"
check "upload exits 0" '[ $? -eq 0 ]'
check "upload verified" 'grep -q "\"status\": \"verified\"" "$work/upload.json"'
"$capsule" upload --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port --start \
  >"$work/upload_start.txt" 2>&1
check "upload --start exits 0" '[ $? -eq 0 ]'
check "upload --start: started" 'grep -q "mission start: started" "$work/upload_start.txt"'

sed 's/"thrust_n": 17.65/"thrust_n": 99.0/' "$data/hand_written_trajectory.json" >"$work/too_much_thrust.json"
"$capsule" stream --trajectory "$work/too_much_thrust.json" --udp 127.0.0.1:$port 2>"$work/limits.log"
check "limits: exit 2" '[ $? -eq 2 ]'
check "limits: the setpoint is named" 'grep -q "setpoint 70 (t = 1.4 s): thrust_n 99 outside \[0, 54\]" "$work/limits.log"'

kill -INT $pid; wait $pid
check "vehicle stops on Ctrl-C with exit 0" '[ $? -eq 0 ]'
check "vehicle reports the uploaded items (120 setpoints: 290 items)" 'grep -q "\"mission_items\": 290" "$work/vehicle.json"'

# The same stream against the closed-loop simulator (the paper's controllers): its
# telemetry must follow the setpoints. The onboard take-off moves the robot for a moment
# (docs/firmware_bridge.md), hence the looser bound than the kinematic backend's 5 cm.
start_vehicle simulator sim_vehicle
sim_pid=$vehicle_pid sim_port=$vehicle_port
check "simulated vehicle started" '[ -n "$sim_port" ]'
"$capsule" stream --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$sim_port \
  --prestream 0.2 --json >"$work/sim_stream.json" 2>"$work/sim_stream.log"
check "stream to the simulator exits 0" '[ $? -eq 0 ]'
check "simulator: completed, all acknowledged, tracked within 0.35 m RMS" \
  'python3 -c "import json,sys; j=json.load(open(\"$work/sim_stream.json\")); sys.exit(0 if j[\"status\"]==\"completed\" and j[\"acknowledged\"]==j[\"sent\"]==120 and j[\"tracking_rms_m\"]<0.35 else 1)"'
kill -INT $sim_pid; wait $sim_pid
check "simulated vehicle stops on Ctrl-C with exit 0" '[ $? -eq 0 ]'

"$capsule" stream --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port \
  --heartbeat-wait 0.5 2>"$work/nobody.log" >/dev/null
check "no vehicle: exit 1" '[ $? -eq 1 ]'
check "no vehicle: says so" 'grep -q "no heartbeat" "$work/nobody.log"'

echo "cli: $passed passed, $fail failed"
echo "$passed passed, $fail failed"
[ $fail -eq 0 ]
