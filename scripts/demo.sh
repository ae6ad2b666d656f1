#!/usr/bin/env bash
# Command one: install what is missing, build the CLI (only: the tests, benchmarks and Python
# module are scripts/test.sh's), and run the main job on the built-in demo scene: `castle`
# rendered from its two rigs and composited (bezier/mix, and hard, linear, paper to compare),
# into demo-out/ (see demo-out/README.txt). A re-run with nothing changed is quick.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --demo
if [ -f build/CMakeCache.txt ]; then
    MULTIRIG_BUILD_TARGET=multirig_cli scripts/build.sh build
else
    MULTIRIG_BUILD_TARGET=multirig_cli scripts/build.sh build -DMULTIRIG_TESTS=OFF \
        -DMULTIRIG_BENCH=OFF -DMULTIRIG_PYTHON=OFF
fi
build/multirig demo -o demo-out "$@"
