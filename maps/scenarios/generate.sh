#!/usr/bin/env bash
# Regenerates the shipped scenario maps with `capsule mapgen` (each scenario's default
# resolution, seed 1). Usage: maps/scenarios/generate.sh [path/to/capsule]
# tests/maps checks that these files equal what the generator writes today.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
capsule=$(cd "$(dirname "${1:-build/capsule}")" && pwd)/$(basename "${1:-build/capsule}")
for s in incline_cliff rough wall building canyon; do
  "$capsule" mapgen "$s" --out "$here/$s.bt"
done
"$capsule" mapgen hills --size 50 --out "$here/hills_50.bt"
