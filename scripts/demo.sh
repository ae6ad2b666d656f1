#!/usr/bin/env bash
# Command one: install what is missing, build, and run the main job on the built-in demo scene:
# `castle` rendered from its two rigs and composited (bezier/mix, and hard, linear, paper to
# compare), into demo-out/ (see demo-out/README.txt). A re-run with nothing changed is quick.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh build
build/multirig demo -o demo-out "$@"
