#!/bin/bash
# CTest driver of the command line: `capsule vehicle` (kinematic backend, then the
# closed-loop simulator) and `capsule stream` / `capsule upload` on loopback with the
# hand-written trajectory,
# then a sequence breaking the limits (exit 2, the setpoint named) and a missing
# vehicle (exit 1); then an ocp-refined trajectory made here by `capsule plan` and
# `capsule refine` on MAP (incline_cliff.bt), streamed to the simulator on that map's
# ground and uploaded.   run_cli_e2e.sh CAPSULE DATA_DIR WORK_DIR MAP
#
# Real processes on real sockets and the wall clock: the checks here are what does not
# depend on the machine's speed (exit codes, statuses, counts, messages, where the
# vehicle ends). How closely the vehicle tracks, and that every setpoint is echoed, is
# checked on the simulated clock: firmware_bridge_end_to_end_test (the kinematic
# vehicle) and mission_simulated_vehicle_test (the closed-loop simulator on this map);
# here those figures are printed only.
set -u
capsule=$1 data=$2 work=$3 map=$4
rm -rf "$work"; mkdir -p "$work"  # the waits below read logs: none from an earlier run
source "$(dirname "$0")/../cli_helpers.sh"

# Link timing for a machine shared with other jobs (the robot file's is for a real
# link): a stall of either process must not count as a fault. The ground waits 60 s for
# a heartbeat, sends a mode command again after 5 s (5 times) and counts 30 s without a
# heartbeat as link loss; the vehicle holds after 30 s without a setpoint; both resend a
# mission message after 2 s (20 times).
slack=(--set bridge.heartbeat_wait_s=60 --set bridge.command_timeout_s=5 --set bridge.link_timeout_s=30
  --set bridge.setpoint_timeout_s=30 --set bridge.mission_timeout_s=2)

# run_vehicle BACKEND NAME ARGS...: `capsule vehicle` on a port the OS picks, writing
# NAME.json / NAME.log; sets vehicle_pid and vehicle_port. The test stops each vehicle
# with Ctrl-C; --duration 280 s (under CTest's 300 s) only ends one left behind.
run_vehicle() {
  local backend=$1 name=$2
  shift 2
  start_vehicle "$capsule" "$work/$name.log" --backend "$backend" --duration 280 --json "${slack[@]}" "$@" \
    >"$work/$name.json"
}

run_vehicle kinematic vehicle
pid=$vehicle_pid port=$vehicle_port
check "vehicle started" '[ -n "$port" ]'

# stream_figures NAME: the stream's counts and tracking as printed (not checked: see above).
stream_figures() {
  python3 -c "import json; j=json.load(open('$work/$1.json')); print('$1: sent %d, acknowledged %d, commands %d/%d, tracking RMS %.3f m (air %.3f, wheel %.3f), max %.3f m' % (j['sent'], j['acknowledged'], j['commands_acknowledged'], j['commands_sent'], j['tracking_rms_m'], j['tracking_air_rms_m'], j['tracking_wheel_rms_m'], j['tracking_max_m']))"
}

# stream_hand_written PORT NAME: the hand-written trajectory (120 setpoints; wheel,
# transition, air) streamed to the vehicle on PORT, writing NAME.json / NAME.log: exit
# 0, completed, every setpoint sent, the 3 mode commands acknowledged, echoes (the last
# ones may miss the streamer's 1 s wait after a stall) and telemetry received.
stream_hand_written() {
  local port=$1 name=$2
  "$capsule" stream --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port \
    --prestream 0.2 --json "${slack[@]}" >"$work/$name.json" 2>"$work/$name.log"
  check "$name: exits 0" '[ $? -eq 0 ]'
  stream_figures "$name"
  check "$name: completed, all 120 sent, 3 mode commands acknowledged, echoes and telemetry received" \
    'python3 -c "import json,sys; j=json.load(open(\"$work/$name.json\")); sys.exit(0 if j[\"status\"]==\"completed\" and j[\"sent\"]==120 and j[\"commands_acknowledged\"]==3 and 0<j[\"acknowledged\"]<=120 and j[\"telemetry_samples\"]>0 else 1)"'
}

stream_hand_written $port stream
check "progress lines on stderr" 'grep -q "acknowledged" "$work/stream.log"'

"$capsule" upload --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port --json "${slack[@]}" \
  >"$work/upload.json" 2>"$work/upload.log"
check "upload exits 0" '[ $? -eq 0 ]'
check "upload verified" 'grep -q "\"status\": \"verified\"" "$work/upload.json"'
sed 's/"thrust_n": 17.65/"thrust_n": 99.0/' "$data/hand_written_trajectory.json" >"$work/too_much_thrust.json"
"$capsule" stream --trajectory "$work/too_much_thrust.json" --udp 127.0.0.1:$port 2>"$work/limits.log"
check "limits: exit 2" '[ $? -eq 2 ]'
check "limits: the setpoint is named" 'grep -q "setpoint 70 (t = 1.4 s): thrust_n 99 outside \[0, 54\]" "$work/limits.log"'

kill -INT $pid; wait $pid
check "vehicle stops on Ctrl-C with exit 0" '[ $? -eq 0 ]'
check "vehicle reports the uploaded items (120 setpoints: 290 items)" 'grep -q "\"mission_items\": 290" "$work/vehicle.json"'

# A vehicle standing at the first setpoint (0, 0, 0.14) starts the mission it was given;
# one standing 2 m away refuses and says why (bridge.max_setpoint_jump_m).
run_vehicle kinematic start_vehicle
start_pid=$vehicle_pid
"$capsule" upload --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$vehicle_port --start \
  "${slack[@]}" >"$work/upload_start.txt" 2>&1
check "upload --start exits 0" '[ $? -eq 0 ]'
check "upload --start: started" 'grep -q "mission start: started" "$work/upload_start.txt"'
kill -INT $start_pid; wait $start_pid
run_vehicle kinematic far_vehicle --start 2,0,0.14
far_pid=$vehicle_pid
"$capsule" upload --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$vehicle_port --start \
  "${slack[@]}" >"$work/upload_far.txt" 2>&1
check "upload --start away from the first setpoint: exit 1" '[ $? -eq 1 ]'
check "upload --start away from the first setpoint: the vehicle's reason" \
  'grep -q "vehicle says \"start refused: 2.00 m from setpoint 0 (max 0.50)\"" "$work/upload_far.txt"'
kill -INT $far_pid; wait $far_pid

# The same stream against the closed-loop simulator (the paper's controllers): it
# switches modes as asked and its telemetry reaches the ground. The hand-written
# sequence is not one a robot can fly (it starts at 0.4 m/s from rest, stops dead, and
# allows 0.4 s of transition where the onboard take-off needs longer), so the robot is
# still on its wheels when it ends; its tracking is printed only.
run_vehicle simulator sim_vehicle
sim_pid=$vehicle_pid sim_port=$vehicle_port
check "simulated vehicle started" '[ -n "$sim_port" ]'
stream_hand_written $sim_port sim_stream
kill -INT $sim_pid; wait $sim_pid
check "simulated vehicle stops on Ctrl-C with exit 0" '[ $? -eq 0 ]'

"$capsule" stream --trajectory "$data/hand_written_trajectory.json" --udp 127.0.0.1:$port \
  --heartbeat-wait 0.5 2>"$work/nobody.log" >/dev/null
check "no vehicle: exit 1" '[ $? -eq 1 ]'
check "no vehicle: says so" 'grep -q "no heartbeat" "$work/nobody.log"'

# End to end with a refined trajectory: roll to the cliff edge of incline_cliff, take
# off, fly over the edge, land 1.4 m lower and roll on (plan 9.8,2 -> 13,2 with the
# deterministic lattice planner: the straight run; a few seconds of refinement, 13 s of
# setpoints).
"$capsule" plan --map "$map" --start 9.8,2 --goal 13,2 --planner lattice --out "$work/plan.json" >"$work/plan.log" 2>&1
check "plan exits 0" '[ $? -eq 0 ]'
"$capsule" refine --plan "$work/plan.json" --map "$map" --out "$work/trajectory.json" >"$work/refine.log" 2>&1
check "refine exits 0" '[ $? -eq 0 ]'
check "refined: wheel, transition, take-off, air, landing, wheel" \
  'python3 -c "import json,sys; m=[s[\"mode\"] for s in json.load(open(\"$work/trajectory.json\"))[\"setpoints\"][\"items\"]]; r=[x for i,x in enumerate(m) if i==0 or m[i-1]!=x]; sys.exit(0 if r==[\"wheel\",\"transition\",\"takeoff\",\"air\",\"landing\",\"wheel\"] else 1)"'
first=$(python3 -c "import json; s=json.load(open('$work/trajectory.json'))['setpoints']['items'][0]; print('%.6f,%.6f,%.6f %.6f' % (*s['position_m'], s['yaw_rad']))")
run_vehicle simulator refined_vehicle --map "$map" --start "${first% *}" --yaw "${first#* }" --heartbeat-rate 2
ref_pid=$vehicle_pid ref_port=$vehicle_port
check "vehicle on the map started" '[ -n "$ref_port" ]'
# The ground side checks every setpoint against the robot file's limits as they are
# (ocp keeps the normalised tilt 0.25 deg inside control.aerial.max_tilt_deg at its knots,
# so the 50 Hz setpoints between them stay inside it too).
"$capsule" stream --trajectory "$work/trajectory.json" --udp 127.0.0.1:$ref_port --json "${slack[@]}" \
  --telemetry-csv "$work/refined_telemetry.csv" >"$work/refined_stream.json" 2>"$work/refined_stream.log"
check "refined stream exits 0" '[ $? -eq 0 ]'
stream_figures refined_stream
# Completed: the streamer's clock waited for the vehicle's lift-off and touch-down.
check "refined: completed, 5 mode commands acknowledged, telemetry in the air and on wheels" \
  'python3 -c "import json,sys; j=json.load(open(\"$work/refined_stream.json\")); sys.exit(0 if j[\"status\"]==\"completed\" and 0<j[\"acknowledged\"]<=j[\"sent\"] and j[\"commands_acknowledged\"]==5 and j[\"tracking_air_samples\"]>0 and j[\"tracking_wheel_samples\"]>0 else 1)"'
"$capsule" upload --trajectory "$work/trajectory.json" --udp 127.0.0.1:$ref_port --json "${slack[@]}" \
  >"$work/refined_upload.json" 2>"$work/refined_upload.log"
check "refined upload exits 0" '[ $? -eq 0 ]'
check "refined upload: every item read back identical" \
  'python3 -c "import json,sys; j=json.load(open(\"$work/refined_upload.json\")); sys.exit(0 if j[\"status\"]==\"verified\" and j[\"mismatches\"]==0 and j[\"items\"]>2*j[\"setpoints\"] else 1)"'
kill -INT $ref_pid; wait $ref_pid
check "vehicle on the map stops with exit 0" '[ $? -eq 0 ]'
check "vehicle ended on the wheels near the goal (0.3 m)" \
  'python3 -c "import json,sys,math; v=json.load(open(\"$work/refined_vehicle.json\")); g=json.load(open(\"$work/trajectory.json\"))[\"setpoints\"][\"items\"][-1][\"position_m\"]; d=math.hypot(v[\"x_m\"]-g[0], v[\"y_m\"]-g[1]); print(\"vehicle ended %.3f m from the last setpoint\" % d); sys.exit(0 if d<0.3 and abs(v[\"z_m\"]-g[2])<0.05 else 1)"'

# Ctrl-C while streaming (the refined trajectory, 13 s, to a kinematic vehicle), once
# the first progress line says it streams: hold is requested and acknowledged first,
# exit 1. Then link loss: the vehicle frozen (SIGSTOP) mid-stream, the stream stops
# after --link-timeout and says so, exit 1 (a stall before the freeze is link loss too).
# Each waits at most 60 s for the stream's first progress line.
run_vehicle kinematic fault_vehicle --start "${first% *}" --heartbeat-rate 5
f_pid=$vehicle_pid f_port=$vehicle_port
check "fault vehicle started" '[ -n "$f_port" ]'
rm -f "$work/ctrlc.log" "$work/linkloss.log"
"$capsule" stream --trajectory "$work/trajectory.json" --udp 127.0.0.1:$f_port --prestream 0.2 --json \
  "${slack[@]}" >"$work/ctrlc.json" 2>"$work/ctrlc.log" &
s_pid=$!
wait_for_line "$work/ctrlc.log" ', sent [1-9]' 60
kill -INT $s_pid; wait $s_pid
check "Ctrl-C: exit 1" '[ $? -eq 1 ]'
check "Ctrl-C: interrupted, hold acknowledged" \
  'python3 -c "import json,sys; j=json.load(open(\"$work/ctrlc.json\")); sys.exit(0 if j[\"status\"].startswith(\"interrupted\") and j[\"message\"]==\"hold acknowledged\" and 0<j[\"sent\"]<600 else 1)"'
"$capsule" stream --trajectory "$work/trajectory.json" --udp 127.0.0.1:$f_port --prestream 0.2 \
  "${slack[@]}" --link-timeout 1 --json >"$work/linkloss.json" 2>"$work/linkloss.log" &
s_pid=$!
wait_for_line "$work/linkloss.log" ', sent [1-9]' 60
kill -STOP $f_pid
wait $s_pid
check "link loss: exit 1" '[ $? -eq 1 ]'
check "link loss: reported with the setpoint" 'grep -q "\"status\": \"link lost\"" "$work/linkloss.json" && grep -q "no heartbeat for 1 s at setpoint" "$work/linkloss.json"'
kill -CONT $f_pid; kill -INT $f_pid; wait $f_pid
check "fault vehicle stops with exit 0" '[ $? -eq 0 ]'

echo "cli: $passed passed, $fail failed"
echo "$passed passed, $fail failed"
[ $fail -eq 0 ]
