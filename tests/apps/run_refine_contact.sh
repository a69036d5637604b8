#!/bin/bash
# A wheel segment the ground cannot carry is refused by `capsule refine` with the
# binding contact limit named, exit 3 (no solution): the hand-written incline_cliff plan
# on a robot whose wheels.friction_coefficient (0.1) is below the incline's tan(10 deg)
# = 0.18. The text names the wheel, the time and what mu allows; --json gives the limit
# as binding_limit.
# Usage: run_refine_contact.sh CAPSULE PLAN MAP OUT_DIR
capsule=$1 plan=$2 map=$3 out=$4
mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

refine=(refine --plan "$plan" --map "$map" --set wheels.friction_coefficient=0.1)
timeout 600 "$capsule" "${refine[@]}" --out "$out/never.json" >"$out/text.out" 2>"$out/text.err" </dev/null
rc=$?
check "text: exit 3 (got $rc)" '[ "$rc" -eq 3 ]'
check "text: names the friction ($(head -c 400 "$out/text.err"))" \
  'grep -q "refinement failed: segment 0 (wheel): .*binding limit: wheel [12] friction at t = [0-9.]* s: the motion needs [0-9.]* N of friction on [0-9.]* N of normal force; mu 0.10 allows" "$out/text.err"'
check "text: no trajectory written" '[ ! -e "$out/never.json" ]'

timeout 600 "$capsule" "${refine[@]}" --json >"$out/json.out" 2>"$out/json.err" </dev/null
rc=$?
check "json: exit 3 (got $rc)" '[ "$rc" -eq 3 ]'
check "json: binding_limit ($(head -c 400 "$out/json.out"))" \
  'python3 -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d[\"binding_limit\"] in (\"wheel 1 friction\", \"wheel 2 friction\") and d[\"failed_segment\"] == 0 and d[\"status\"] == \"infeasible\" and \"failed_t_s\" in d else 1)" "$out/json.out"'

echo "refine contact: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
