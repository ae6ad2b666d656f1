#!/usr/bin/env bash
# Command one: install, build, run the main job on the built-in demo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh build
out=demo-out
mkdir -p "$out"
data=../shared/data/openexr-images/LowResLeftView
for f in Balls Leaves Trunks; do build/multirig inspect "$data/$f.exr"; done
build/multirig flatten "$data/Balls.exr" "$data/Leaves.exr" "$data/Trunks.exr" -o "$out/LowResLeftView.png"
build/multirig flatten "$data/Balls.exr" "$data/Leaves.exr" "$data/Trunks.exr" -o "$out/LowResLeftView.exr"
echo "multirig: demo written to $out/"
