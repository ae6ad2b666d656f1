#!/usr/bin/env bash
# CI's fuzz step: installs clang if missing, builds the harnesses (build-fuzz/), replays every
# committed corpus file (and, for the reader, every file of tests/data, whole), then fuzzes
# each harness for FUZZ_SECONDS (default 60). Fails when any input crashes, leaks, times out or
# allocates over the limit; the inputs are in build-fuzz/out/<harness>/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
dir=${FUZZ_BUILD_DIR:-build-fuzz}
scripts/install-deps.sh --fuzz
scripts/fuzz-build.sh "$dir"

harnesses=(reader shot scene frame_pattern)
failed=()
for name in "${harnesses[@]}"; do
    inputs=("fuzz/corpus/$name"/*)
    if [ "$name" = reader ] && [ -d tests/data ]; then
        while IFS= read -r -d '' f; do inputs+=("$f"); done \
            < <(find tests/data -type f ! -name '*.md' ! -name LICENSE -print0)
    fi
    mkdir -p "$dir/out/$name/tmp"
    echo "multirig: replaying ${#inputs[@]} inputs of $name"
    if ! TMPDIR="$PWD/$dir/out/$name/tmp" "$dir/fuzz/fuzz_$name" -rss_limit_mb=2048 \
        -malloc_limit_mb=1024 -timeout=10 "${inputs[@]}" >"$dir/out/$name/replay.log" 2>&1; then
        tail -n 40 "$dir/out/$name/replay.log"
        failed+=("$name (replay)")
    fi
done
for name in "${harnesses[@]}"; do
    FUZZ_BUILD_DIR=$dir scripts/fuzz.sh "$name" "$seconds" || failed+=("$name (fuzzing)")
done
if ((${#failed[@]})); then
    echo "multirig: fuzzing found problems in: ${failed[*]}" >&2
    exit 1
fi
echo "multirig: fuzzing clean (${harnesses[*]}, ${seconds}s each)"
