#!/bin/bash
# CTest driver: `capsule vehicle --map incline_cliff.bt` (the closed-loop simulator on
# the map's ground, at the default mission's start) and `capsule mission --upload` on
# loopback: the default mission is planned, refined, simulated, then uploaded to the
# vehicle, started and watched. Checks that the mission was verified item by item and
# flown (the ground received telemetry in both modes) and, from the vehicle's final
# state, that it ended at the goal: the vehicle flies the uploaded mission on its own
# simulation steps, so a stall of either process delays the flight but does not change
# it. How closely the ground's telemetry follows the setpoints depends here on the
# machine's speed (the ground's clock against the vehicle's); it is printed, and the
# flight itself is checked on the simulated clock by mission_simulated_vehicle_test.
#   run_vehicle_mission.sh CAPSULE SOURCE_DIR WORK_DIR
set -u
capsule=$1 src=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
source "$src/tests/cli_helpers.sh"

# Link timing for a machine shared with other jobs (the robot file's is for a real
# link): the ground waits 60 s for a heartbeat, sends a command again after 5 s (5
# times) and counts 30 s without a heartbeat as link loss; both resend a mission message
# after 2 s (20 times). The watch gives the vehicle the mission's 42 s plus 30 s.
slack=(--set bridge.heartbeat_wait_s=60 --set bridge.command_timeout_s=5 --set bridge.link_timeout_s=30
  --set bridge.mission_timeout_s=2)

# The default mission starts at (1, 2) snapped to the lattice cell centre (1.025, 2.025).
# The test stops the vehicle with Ctrl-C; --duration 280 s (under CTest's 300 s) only
# ends one left behind.
start_vehicle "$capsule" "$work/vehicle.log" --map maps/scenarios/incline_cliff.bt --start 1.025,2.025,0.14 \
  --duration 280 --json "${slack[@]}" >"$work/vehicle.json"
port=$vehicle_port
check "vehicle started" '[ -n "$port" ]'

"$capsule" mission --out "$work/mission" --upload udp:127.0.0.1:$port --json "${slack[@]}" \
  >"$work/mission.json" 2>"$work/mission.log"
check "capsule mission --upload exits 0" '[ $? -eq 0 ]'
kill -INT $vehicle_pid; wait $vehicle_pid
check "vehicle stops with exit 0" '[ $? -eq 0 ]'

check "uploaded, verified item by item, flown, telemetry on wheels and in the air" \
  'python3 -c "
import json, sys
u = json.load(open(\"$work/mission.json\"))[\"upload\"]
print(\"vehicle mission: %s, wheel %.3f m (%d samples), air %.3f m (%d), max %.3f m, waited %.2f s\" % (u[\"status\"], u[\"tracking_wheel_rms_m\"], u[\"tracking_wheel_samples\"], u[\"tracking_air_rms_m\"], u[\"tracking_air_samples\"], u[\"tracking_max_m\"], u[\"mode_wait_s\"]))
ok = u[\"status\"] == \"flown\" and u[\"mismatches\"] == 0 and u[\"tracking_wheel_samples\"] > 0 and u[\"tracking_air_samples\"] > 0
sys.exit(0 if ok else 1)"'
# Measured 0.000-0.001 m from the last setpoint (three copies at once).
check "vehicle ended holding on the wheels at the goal (0.1 m)" \
  'python3 -c "
import json, math, sys
v = json.load(open(\"$work/vehicle.json\"))
g = json.load(open(\"$work/mission/trajectory.json\"))[\"setpoints\"][\"items\"][-1][\"position_m\"]
d = math.hypot(v[\"x_m\"] - g[0], v[\"y_m\"] - g[1])
print(\"vehicle ended %.3f m from the last setpoint, mode %s, %d mission flown\" % (d, v[\"mode\"], v.get(\"missions_flown\", -1)))
sys.exit(0 if d < 0.1 and abs(v[\"z_m\"] - g[2]) < 0.05 and v[\"mode\"] == \"hold\" and v.get(\"missions_flown\") == 1 else 1)"'

echo "vehicle mission: $passed passed, $fail failed"
[ $fail -eq 0 ]
