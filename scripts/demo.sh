#!/usr/bin/env bash
# Installs what capsule needs (Debian 12), builds it, and runs the main job on the
# shipped defaults. Usage: scripts/demo.sh [capsule arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j "$(nproc)" --target capsule
if [ "$#" -eq 0 ]; then set -- simulate cliff --log out/cliff.csv --png out/cliff.png; fi
mkdir -p out
"$build_dir/capsule" "$@"
