#!/usr/bin/env bash
# Command two: install, build, run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
dir=${MULTIRIG_BUILD_DIR:-build}
scripts/build.sh "$dir" "$@"
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" --timeout 600
