#!/usr/bin/env bash
# Installs what capsule needs (Debian 12), builds it, and runs the main job on the
# shipped defaults: `capsule mission`, the paper's first task (roll up the incline,
# take off, fly over the cliff, land, roll on) planned, refined, flown in the
# closed-loop simulator and reported in out/mission/report.html.
# Usage: scripts/demo.sh [capsule arguments]   (with none: capsule mission)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j "$(nproc)" --target capsule
if [ "$#" -eq 0 ]; then
  "$build_dir/capsule" mission
  echo "open out/mission/report.html in a browser to see the report"
else
  mkdir -p out
  "$build_dir/capsule" "$@"
fi
