#!/usr/bin/env bash
# Installs what capsule needs (Debian 12), configures, builds and runs every test with CTest.
# Usage: scripts/test.sh [extra ctest arguments]; BUILD_DIR (default build) picks the tree.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh
build_dir=${BUILD_DIR:-build}
# Tests that read the real maps and logs find them here; they skip with a reason without.
if [ -z "${CAPSULE_SHARED_DATA:-}" ] && [ -d ../shared/data ]; then
  export CAPSULE_SHARED_DATA=$(cd ../shared/data && pwd)
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j "$(nproc)"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
