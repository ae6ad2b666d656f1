#!/usr/bin/env bash
# Builds multirig in Release into build/ (or $1), incrementally: scripts/build.sh [DIR [CMAKE ARGS]]
# The folder is configured when it is new or when CMake arguments are given (a re-run without
# them only builds). MULTIRIG_BUILD_TARGET builds one target (the demo: multirig_cli) instead of
# all. ccache is used when the machine has it (not a dependency: it only makes re-builds faster).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build}
shift || true
launcher=()
if command -v ccache >/dev/null 2>&1; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$(dirname "$PWD")}
fi
if [ ! -f "$dir/CMakeCache.txt" ] || (($#)); then
    cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
fi
target=()
[ -n "${MULTIRIG_BUILD_TARGET:-}" ] && target=(--target "$MULTIRIG_BUILD_TARGET")
cmake --build "$dir" -j"$(nproc)" "${target[@]}"
