#!/bin/bash
# Every output is written atomically and never over an input:
#  - with the file-size limit at 0 (`ulimit -f 0`, SIGXFSZ ignored, so a write fails with
#    EFBIG as on a full disk) every writer exits non-zero and leaves the old file
#    byte for byte as it was, with no temporary file beside it;
#  - an output that is one of the run's inputs (the same file by identity: the same name,
#    a hard link or a symlink) is refused with exit 2 before any work;
#  - `stream --telemetry-csv F` leaves F alone when the stream never starts;
#  - `simulate --trajectory T --png F` draws F.
# Usage: run_outputs.sh CAPSULE PLAN MAP OUT_DIR
#   PLAN: a solved plan.json made on MAP.
capsule=$1 plan=$2 map=$3 out=$4
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

# full NAME FILE ARGS...: FILE holds old bytes; `capsule ARGS` with no room to write
# exits non-zero, FILE keeps its old bytes, and no temporary file is left beside it.
full() {
  local name=$1 file=$2 rc
  shift 2
  printf 'old bytes of %s\n' "$name" >"$file"
  cp "$file" "$out/$name.expected"
  (trap '' XFSZ; ulimit -f 0; exec timeout 300 "$capsule" "$@") >/dev/null 2>"$out/$name.err" </dev/null
  rc=$?
  check "$name: exit non-zero on a failed write (got $rc)" '[ "$rc" -ne 0 ] && [ "$rc" -ne 2 ]'
  check "$name: $file unchanged ($(head -c 200 "$out/$name.err"))" 'cmp -s "$file" "$out/$name.expected"'
  check "$name: no temporary file left ($(ls -A "$(dirname "$file")" | grep '^\.' | head -3))" \
    '! ls -A "$(dirname "$file")" | grep -q "^\..*\.[A-Za-z0-9]\{6\}"'
}

# A refined trajectory of the plan (5 Hz: few setpoints), a ULog, a flight-log CSV and a fitted robot of a short simulated flight.
trajectory=$out/trajectory.json
"$capsule" refine --plan "$plan" --map "$map" --rate 5 --out "$trajectory" >/dev/null 2>&1
check "refine writes the trajectory" '[ -s "$trajectory" ]'
cp "$(dirname "$0")/../sysid/fuzz_corpus/all_messages.ulg" "$out/v.ulg"
"$capsule" simulate hover --log "$out/c.csv" >/dev/null 2>&1
check "simulate hover --log writes the log" '[ -s "$out/c.csv" ]'

mkdir -p "$out/w"
full plan_out "$out/w/p.json" plan --map "$map" --start 1,2 --goal 15,2 --planner lattice --out "$out/w/p.json"
full plan_png "$out/w/p.png" plan --map "$map" --start 1,2 --goal 15,2 --planner lattice --png "$out/w/p.png"
full refine_out "$out/w/t.json" refine --plan "$plan" --map "$map" --rate 5 --out "$out/w/t.json"
full refine_png "$out/w/r.png" refine --plan "$plan" --map "$map" --rate 5 --png "$out/w/r.png"
full mapgen_out "$out/w/m.bt" mapgen wall --out "$out/w/m.bt"
full map_render_out "$out/w/m.png" map render "$map" --out "$out/w/m.png"
full map_scan_out "$out/w/s.bt" map scan "$map" --out "$out/w/s.bt" --sensor points --path "1,2 3,2"
full log_export_out "$out/w/e.csv" log export "$out/v.ulg" --topic imu --out "$out/w/e.csv"
full fit_out "$out/w/f.yaml" fit --log "$out/c.csv" --out "$out/w/f.yaml"
full simulate_log "$out/w/l.csv" simulate hover --log "$out/w/l.csv"
full simulate_png "$out/w/l.png" simulate hover --png "$out/w/l.png"
full simulate_trajectory_log "$out/w/tl.csv" simulate --trajectory "$trajectory" --map "$map" --log "$out/w/tl.csv"
full simulate_trajectory_png "$out/w/tl.png" simulate --trajectory "$trajectory" --map "$map" --png "$out/w/tl.png"
mkdir -p "$out/mission"
full mission_out "$out/mission/plan.json" mission --out "$out/mission"

# --png with --trajectory draws the picture.
rm -f "$out/tp.png"
"$capsule" simulate --trajectory "$trajectory" --map "$map" --png "$out/tp.png" >"$out/tp.out" 2>&1
check "simulate --trajectory --png draws the picture ($(tail -c 200 "$out/tp.out"))" \
  '[ -s "$out/tp.png" ] && grep -q "plots: $out/tp.png" "$out/tp.out"'

# An output that is one of the run's inputs: exit 2, the input untouched.
same() {
  local name=$1 file=$2 pattern=$3
  shift 3
  cp "$file" "$out/$name.expected"
  refused "$name" "$pattern" "$@"
  check "$name: $file unchanged" 'cmp -s "$file" "$out/$name.expected"'
}
cp "$plan" "$out/p.json" && cp "$trajectory" "$out/t.json" && cp "$map" "$out/map.bt"
ln -f "$out/p.json" "$out/p_hard.json" && ln -sf "$out/t.json" "$out/t_link.json"
same fit_log_is_out "$out/c.csv" "--out '.*c.csv' is the same file as the input --log" \
  fit --log "$out/c.csv" --out "$out/c.csv"
same export_file_is_out "$out/v.ulg" "--out '.*v.ulg' is the same file as the input FILE" \
  log export "$out/v.ulg" --topic imu --out "$out/v.ulg"
same refine_plan_is_out "$out/p.json" "--out '.*p.json' is the same file as the input --plan" \
  refine --plan "$out/p.json" --map "$map" --out "$out/p.json"
same refine_plan_hard_link "$out/p.json" "--out '.*p_hard.json' is the same file as the input --plan" \
  refine --plan "$out/p.json" --map "$map" --out "$out/p_hard.json"
same plan_map_is_out "$out/map.bt" "--out '.*map.bt' is the same file as the input --map" \
  plan --map "$out/map.bt" --start 1,2 --goal 15,2 --planner lattice --out "$out/map.bt"
same simulate_trajectory_is_log "$out/t.json" "--log '.*t.json' is the same file as the input --trajectory" \
  simulate --trajectory "$out/t.json" --map "$map" --log "$out/t.json"
same simulate_trajectory_symlink "$out/t.json" "--png '.*t_link.json' is the same file as the input --trajectory" \
  simulate --trajectory "$out/t.json" --map "$map" --png "$out/t_link.json"
same stream_telemetry_is_trajectory "$out/t.json" "--telemetry-csv '.*t.json' is the same file as the input" \
  stream --udp 127.0.0.1:9 --trajectory "$out/t.json" --telemetry-csv "$out/t.json" --heartbeat-wait 0.2
same render_out_is_map "$out/map.bt" "--out '.*map.bt' is the same file as the input FILE" \
  map render "$out/map.bt" --out "$out/map.bt"
same mission_map_in_out "$out/mission/plan.json" "--out '.*plan.json' is the same file as the input --map" \
  mission --map "$out/mission/plan.json" --start 1,2 --goal 15,2 --out "$out/mission"

# A stream that never starts (no vehicle answers) leaves --telemetry-csv alone.
printf 'old telemetry\n' >"$out/tel.csv"
timeout 60 "$capsule" stream --udp 127.0.0.1:9 --trajectory "$trajectory" --telemetry-csv "$out/tel.csv" \
  --heartbeat-wait 0.3 >/dev/null 2>"$out/tel.err"
rc=$?
check "stream with no vehicle: exit 1 (got $rc)" '[ "$rc" -eq 1 ]'
check "stream with no vehicle: --telemetry-csv untouched" '[ "$(cat "$out/tel.csv")" = "old telemetry" ]'

# A stream that runs with no room to write the telemetry: exit 1, the old file kept.
start_vehicle "$capsule" "$out/vehicle.err" --duration 60 >/dev/null
if [ -n "$vehicle_port" ]; then
  full stream_telemetry "$out/w/tel.csv" stream --udp "127.0.0.1:$vehicle_port" --trajectory "$trajectory" \
    --telemetry-csv "$out/w/tel.csv"
else
  echo "FAIL: the vehicle did not listen ($(head -c 300 "$out/vehicle.err"))"
  fail=$((fail + 1))
fi
[ -n "$vehicle_pid" ] && kill "$vehicle_pid" 2>/dev/null && wait "$vehicle_pid" 2>/dev/null

echo "outputs: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
