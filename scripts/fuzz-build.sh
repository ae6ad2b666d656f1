#!/usr/bin/env bash
# Configures (once) and builds the fuzz build: clang, the library with coverage + ASan + UBSan,
# the harnesses of fuzz/ and nothing else (no tests, no benchmarks, no CLI).
#   scripts/fuzz-build.sh [DIR [TARGET...]]     (default: build-fuzz, every harness)
# Assertions stay on (-O1 -g without NDEBUG): a broken invariant is a finding too.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-fuzz}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(fuzz_reader fuzz_shot fuzz_scene fuzz_frame_pattern)
launcher=()
if command -v ccache >/dev/null 2>&1; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$(dirname "$PWD")}
fi
if [ ! -f "$dir/CMakeCache.txt" ]; then
    CC=clang CXX=clang++ cmake -S . -B "$dir" -DMULTIRIG_FUZZ=ON -DMULTIRIG_TESTS=OFF \
        -DMULTIRIG_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" "${launcher[@]}" >/dev/null
fi
cmake --build "$dir" -j"$(nproc)" --target "${targets[@]}"
