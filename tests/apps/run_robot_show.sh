#!/bin/bash
# `capsule robot show`: the shipped default verbatim, a file every key of `robot keys`
# is in and that reads back as the same robot; with --robot and --set the robot in
# effect, again a robot file that shows as itself; bad input exits 2 with the reason.
# Usage: run_robot_show.sh CAPSULE SHIPPED_ROBOT_YAML OUT_DIR
capsule=$1 shipped=$2 out=$3
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"

"$capsule" robot show >"$out/default.yaml" 2>"$out/default.err"
rc=$?
check "show: exit 0 (got $rc: $(head -c 300 "$out/default.err"))" '[ "$rc" -eq 0 ]'
check "show: begins with the shipped file verbatim" 'cmp -s -n "$(stat -c %s "$shipped")" "$shipped" "$out/default.yaml"'
"$capsule" robot keys >"$out/keys.txt"
# Every key `robot keys` lists is a value of the shown file (sections flattened with dots;
# a list of rotors counts as one value), and the file holds no other.
python3 - "$out/default.yaml" "$out/keys.txt" >"$out/keys.diff" <<'PY'
import sys, yaml
shown = yaml.safe_load(open(sys.argv[1]))
def flat(node, prefix):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from flat(v, prefix + k + ".")
    else:
        yield prefix[:-1]
keys = set(open(sys.argv[2]).read().split())
have = set(flat(shown, ""))
for k in sorted(keys - have): print("missing", k)
for k in sorted(have - keys): print("extra", k)
PY
check "show: holds every key of robot keys, and no other ($(head -c 300 "$out/keys.diff"))" \
  '[ -s "$out/keys.txt" ] && [ ! -s "$out/keys.diff" ]'
check "show: its output is a valid robot file" \
  '"$capsule" robot check --robot "$out/default.yaml" | grep -q "robot file OK: capsulebot, 1.8 kg"'

"$capsule" robot show --robot "$out/default.yaml" --set body.mass_kg=2.5 >"$out/heavy.yaml" 2>"$out/heavy.err"
rc=$?
check "show --robot --set: exit 0 (got $rc: $(head -c 300 "$out/heavy.err"))" '[ "$rc" -eq 0 ]'
check "show --set: the override is in effect" \
  '"$capsule" robot check --robot "$out/heavy.yaml" | grep -q "robot file OK: capsulebot, 2.5 kg"'
"$capsule" robot show --robot "$out/heavy.yaml" >"$out/heavy_again.yaml" 2>/dev/null
check "show --robot: a shown file shows as itself" 'cmp -s "$out/heavy.yaml" "$out/heavy_again.yaml"'

refused show_missing_file "File does not exist: $out/missing.yaml" robot show --robot "$out/missing.yaml"
refused show_unknown_key "'nope': unknown key" robot show --set nope=1
refused show_out_of_range "'body.mass_kg': value -1 is outside" robot show --set body.mass_kg=-1

echo "robot show: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
