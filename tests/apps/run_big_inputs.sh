#!/bin/bash
# Inputs that would ask for more memory than a machine has are refused before the
# allocation, with exit 2 and what is wrong: a 45 MB robot file, and flight-log CSVs
# whose timestamps are in milliseconds or nanoseconds (read as seconds, they stretch the
# log's span 1000 or 1e9 times, and the aligned grid with it). The address space is
# capped at 4 GB, so an allocation that would pass these checks fails fast instead.
# Usage: run_big_inputs.sh CAPSULE OUT_DIR
capsule=$1 out=$2
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/../cli_helpers.sh"
ulimit -v 4000000

"$capsule" robot show >"$out/robot.yaml" 2>/dev/null
python3 - "$out/robot.yaml" "$out/big_robot.yaml" <<'PY'
import sys
text = open(sys.argv[1]).read()
with open(sys.argv[2], "w") as f:
    f.write(text)
    f.write("padding:\n")
    f.write("".join("  k%d: [%s]\n" % (i, ", ".join(["1.0"] * 20)) for i in range(400000)))
PY
refused robot_file_45mb "big_robot.yaml: [0-9]* bytes, larger than a robot file can be (1048576 bytes)" \
  robot check --robot "$out/big_robot.yaml"

"$capsule" simulate hover --log "$out/c.csv" >/dev/null 2>&1
python3 - "$out/c.csv" "$out" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
for name, factor in (("ms", 1e3), ("ns", 1e9)):
    with open("%s/c_%s.csv" % (sys.argv[2], name), "w") as f:
        w = csv.writer(f)
        w.writerow(rows[0])
        for r in rows[1:]:
            w.writerow([repr(float(r[0]) * factor)] + r[1:])
PY
refused csv_milliseconds "asks for .* rows, more than .*: are its timestamps in seconds?" \
  fit --log "$out/c_ms.csv" --out "$out/f.yaml"
refused csv_nanoseconds "asks for .* rows, more than .*: are its timestamps in seconds?" \
  fit --log "$out/c_ns.csv" --out "$out/f.yaml"
check "the simulated log itself still fits" '"$capsule" fit --log "$out/c.csv" --out "$out/f.yaml" >/dev/null 2>&1; [ $? -ne 2 ]'

echo "big inputs: $passed passed, $fail failed"
[ "$fail" -eq 0 ]
