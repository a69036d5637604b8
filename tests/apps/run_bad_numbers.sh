#!/bin/bash
# Every numeric flag refuses NaN, infinities, out-of-range and wrapped values with one
# clear line and exit 2, before any work (no socket is opened, no file is read).
# Usage: run_bad_numbers.sh CAPSULE TRAJECTORY MAP OUT_DIR
capsule=$1 traj=$2 map=$3 out=$4
mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

link=(--udp 127.0.0.1:9 --trajectory "$traj")
refused stream_max_jump_nan 'max-jump.*not a finite number' stream "${link[@]}" --max-jump nan
refused stream_max_air_speed_nan 'max-air-speed.*not a finite number' stream "${link[@]}" --max-air-speed nan
refused stream_heartbeat_wait_nan 'heartbeat-wait.*not a finite number' stream "${link[@]}" --heartbeat-wait nan
refused stream_prestream_inf 'prestream.*not a finite number' stream "${link[@]}" --prestream inf
refused stream_target_system_wrap 'target-system.*outside \[1, 255\]' stream "${link[@]}" --target-system 257
refused upload_max_jump_nan 'max-jump.*not a finite number' upload "${link[@]}" --max-jump nan
refused upload_timeout_nan 'timeout.*not a finite number' upload "${link[@]}" --timeout nan
refused vehicle_duration_nan 'duration.*not a finite number' vehicle --udp 127.0.0.1:0 --duration nan
refused vehicle_duration_inf 'duration.*not a finite number' vehicle --udp 127.0.0.1:0 --duration inf
refused vehicle_start_nan 'start.*not a finite number' vehicle --udp 127.0.0.1:0 --duration 0.1 --start nan,0,0
refused vehicle_yaw_nan 'yaw.*not a finite number' vehicle --udp 127.0.0.1:0 --duration 0.1 --yaw nan
refused vehicle_telemetry_rate_nan 'telemetry-rate.*not a finite number' vehicle --udp 127.0.0.1:0 --duration 0.1 --telemetry-rate nan
refused mission_time_limit_inf 'time-limit.*not a finite number' mission --time-limit inf --out "$out/mission"
refused mission_rate_nan 'rate.*not a finite number' mission --rate nan --out "$out/mission"
refused plan_time_limit_inf 'time-limit.*not a finite number' plan --map "$map" --start 1,2 --goal 15,2 --time-limit inf
refused plan_iterations_negative 'iterations.*negative' plan --map "$map" --start 1,2 --goal 15,2 --iterations -1
refused plan_seed_negative 'seed.*negative' plan --map "$map" --start 1,2 --goal 15,2 --seed -1
refused refine_rate_nan 'rate' refine --plan /nonexistent.json --map "$map" --rate nan
refused map_render_below_nan 'below.*not a finite number' map render "$map" --out "$out/r.png" --below nan
refused mapgen_resolution_nan 'resolution.*not a finite number' mapgen wall --out "$out/w.bt" --resolution nan
refused mapgen_size_inf 'size.*not a finite number' mapgen hills --out "$out/h.bt" --size inf
refused simulate_seed_negative 'seed' simulate hover --seed -1
# A whole-number robot-file value beyond int's range is refused as outside the field's own
# range, not int's (nor as the wrapped result of the cast, -2147483648).
refused set_substeps_overflow "'sim.substeps': value 3e+09 is outside \\[1, 1000\\]" robot check --set sim.substeps=3e9
refused set_substeps_inf "'sim.substeps'" robot check --set sim.substeps=.inf
# Control rates and integrator steps the simulated loops cannot be stable at.
refused control_rate_unstable "'sim.control_rate_hz': 10 Hz cannot be stable: the aerial rate loop (roll" \
  robot check --set sim.control_rate_hz=10
refused control_rate_unstable_fly "'sim.control_rate_hz': 10 Hz cannot be stable" \
  simulate fly --set sim.control_rate_hz=10
refused control_rate_unstable_gain "'sim.control_rate_hz': 15 Hz cannot be stable: the attitude loop (yaw" \
  robot check --set sim.control_rate_hz=15 --set "control.aerial.attitude_p_1_s=[8,8,40]"
refused integrator_step_unstable "'sim.substeps': 1 at 11 Hz gives an integrator step of 90.9 ms; RK4 needs" \
  robot check --set sim.control_rate_hz=11
check "robot check: 12 Hz with 3 substeps is within the bounds" \
  '"$capsule" robot check --set sim.control_rate_hz=12 --set sim.substeps=3 >/dev/null 2>&1'
[ -e "$out/r.png" ] && { echo "FAIL: map render wrote $out/r.png"; fail=$((fail + 1)); }
[ -e "$out/w.bt" ] && { echo "FAIL: mapgen wrote $out/w.bt"; fail=$((fail + 1)); }

echo "bad numbers: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
