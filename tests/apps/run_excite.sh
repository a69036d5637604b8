#!/bin/bash
# capsule excite: writes an identification flight that `capsule simulate --trajectory`
# flies on MAP without a crash, prints one JSON object with --json, and refuses a box
# too small, a duration too short, a bad --box and an unknown parameter (exit 2).
# Usage: run_excite.sh CAPSULE MAP QUAD_ROBOT OUT_DIR
capsule=$1 map=$2 quad=$3 out=$4
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

"$capsule" excite --out "$out/e.json" --map "$map" --box 2:8,4:10,0:3 --duration 30 >"$out/e.out" 2>&1
rc=$?
check "excite exits 0 (got $rc: $(tail -c 300 "$out/e.out"))" '[ "$rc" -eq 0 ] && [ -s "$out/e.json" ]'
check "excite names the sweeps" 'grep -q "the pitch sweep" "$out/e.out" && grep -q "wheel speed steps" "$out/e.out"'
"$capsule" simulate --trajectory "$out/e.json" --json >"$out/s.json" 2>"$out/s.err"
rc=$?
check "simulate --trajectory flies it (got $rc: $(tail -c 300 "$out/s.err"))" '[ "$rc" -eq 0 ]'
check "no crash, completed, air tracking under 0.1 m" \
  'python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if s[\"completed\"] and not s[\"crashed\"] and s[\"position_rmse_m\"][\"air\"] < 0.1 else 1)" "$out/s.json"'

"$capsule" excite --robot "$quad" --out "$out/q.json" --box 0:5,0:5,0:3 --duration 20 --json >"$out/q.json.out" 2>"$out/q.err"
rc=$?
check "excite --json on the quadrotor (got $rc: $(tail -c 300 "$out/q.err"))" '[ "$rc" -eq 0 ]'
check "--json is one object with channels and limits" \
  'python3 -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if len(d[\"channels\"]) == 4 and d[\"wheel_step_speed_mps\"] == 0 and d[\"limits\"] else 1)" "$out/q.json.out"'

refused small_box "--box too small: x span 0.50 m" excite --out "$out/x.json" --box 0:0.5,0:4,0:3
refused low_box "--box too small: z span" excite --out "$out/x.json" --box 0:4,0:4,0:0.7
refused short "too short: the sweeps need at least" excite --out "$out/x.json" --duration 4
refused bad_box "Y range '0:y' is not LO:HI" excite --out "$out/x.json" --box 0:4,0:y,0:3
refused unknown_parameter "unknown parameter 'body.mass_kg'" excite --out "$out/x.json" --unknown body.mass_kg
check "nothing written on refusal" '[ ! -e "$out/x.json" ]'

echo "excite: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
