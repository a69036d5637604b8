#!/bin/bash
# A mission longer than the battery: `capsule mission` on the default mission with a
# 0.03 A h battery (about 2.0 kJ usable above the 20 % reserve, the plan needs about
# 2.4 kJ) exits 3 with status battery, says how much energy is missing and where the
# charge reaches the reserve, writes plan.json (with the state of charge) and stops
# before the refinement. With the shipped battery the plan's state of charge is written.
# Usage: run_battery.sh CAPSULE MAP OUT_DIR
capsule=$1 map=$2 out=$3
rm -rf "$out"
mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

"$capsule" mission --map "$map" --start 1,2 --goal 15,2 --set battery.capacity_ah=0.03 --out "$out/short" --json \
  > "$out/short.json" 2> "$out/short.err"
rc=$?
check "exit 3 (got $rc)" '[ $rc -eq 3 ]'
check "status battery" 'python3 -c "import json,sys; sys.exit(json.load(open(\"$out/short.json\"))[\"status\"] != \"battery\")"'
check "says what is missing and where" 'grep -q "J missing; the charge reaches the 20 % reserve in segment [0-9] (.*) near (" "$out/short.json"'
check "plan.json has the battery" 'python3 -c "
import json, sys
p = json.load(open(\"$out/short/plan.json\"))
b = p[\"battery\"]
soc = [s[\"state_of_charge_end\"] for s in p[\"segments\"]]
ok = b[\"missing_energy_j\"] > 0 and soc[-1] < b[\"reserve_fraction\"] and all(a >= c for a, c in zip(soc, soc[1:]))
sys.exit(not ok)"'
check "no trajectory" '[ ! -e "$out/short/trajectory.json" ]'

"$capsule" plan --map "$map" --start 1,2 --goal 15,2 --planner lattice --out "$out/plan.json" > "$out/plan.txt" 2>&1
check "capsule plan writes the state of charge" 'python3 -c "
import json, sys
p = json.load(open(\"$out/plan.json\"))
b = p[\"battery\"]
sys.exit(not (b[\"missing_energy_j\"] == 0 and 0.9 < b[\"state_of_charge_end\"] < 1 and b[\"usable_energy_j\"] > 1e5))"'

echo "battery CLI: $passed passed, $fail failed"
[ $fail -eq 0 ]
