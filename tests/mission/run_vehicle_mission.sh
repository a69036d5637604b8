#!/bin/bash
# CTest driver: `capsule vehicle --map incline_cliff.bt` (the closed-loop simulator on
# the map's ground, at the default mission's start) and `capsule mission --upload` on
# loopback: the default mission is planned, refined, simulated, then uploaded to the
# vehicle, started and watched. Checks from the ground's telemetry that the vehicle
# tracked and from the vehicle's final state that it ended at the goal.
#   run_vehicle_mission.sh CAPSULE SOURCE_DIR WORK_DIR
set -u
capsule=$1 src=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
source "$src/tests/cli_helpers.sh"

# The default mission starts at (1, 2) snapped to the lattice cell centre (1.025, 2.025).
start_vehicle "$capsule" "$work/vehicle.log" --map maps/scenarios/incline_cliff.bt --start 1.025,2.025,0.14 \
  --duration 240 --json >"$work/vehicle.json"
port=$vehicle_port
check "vehicle started" '[ -n "$port" ]'

"$capsule" mission --out "$work/mission" --upload udp:127.0.0.1:$port --json >"$work/mission.json" 2>"$work/mission.log"
check "capsule mission --upload exits 0" '[ $? -eq 0 ]'
kill -INT $vehicle_pid; wait $vehicle_pid
check "vehicle stops with exit 0" '[ $? -eq 0 ]'

# Bounds (measured 0.006-0.007 m on wheels over 1656 samples, 0.029-0.031 m in the air
# over 104, 0.29-0.30 m at most, three copies at once; capsule simulate on the same
# trajectory: 0.007 / 0.038 m): wheel RMS < 0.05 m (the issue's), air RMS < 0.25 m,
# max < 1 m (a busy machine delays telemetry and steps), the mission verified item by
# item, flown to its end.
check "uploaded, verified, flown and tracked (wheel < 0.05 m, air < 0.25 m RMS, max < 1 m)" \
  'python3 -c "
import json, sys
u = json.load(open(\"$work/mission.json\"))[\"upload\"]
print(\"vehicle mission: %s, wheel %.3f m (%d samples), air %.3f m (%d), max %.3f m, waited %.2f s\" % (u[\"status\"], u[\"tracking_wheel_rms_m\"], u[\"tracking_wheel_samples\"], u[\"tracking_air_rms_m\"], u[\"tracking_air_samples\"], u[\"tracking_max_m\"], u[\"mode_wait_s\"]))
ok = u[\"status\"] == \"flown\" and u[\"mismatches\"] == 0 and u[\"tracking_wheel_samples\"] > 1000 and u[\"tracking_wheel_rms_m\"] < 0.05 and u[\"tracking_air_samples\"] > 50 and u[\"tracking_air_rms_m\"] < 0.25 and u[\"tracking_max_m\"] < 1.0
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
