#!/usr/bin/env bash
# Builds the libFuzzer harnesses (once, incrementally; clang, ASan + UBSan, in build-fuzz/) and
# runs one for SECONDS:  scripts/fuzz.sh NAME SECONDS [libFuzzer options...]
#   NAME: reader | shot | scene | frame_pattern        (fuzz/NAME_fuzzer.cpp)
# The run works on a scratch corpus, build-fuzz/out/NAME/corpus: the committed seeds of
# fuzz/corpus/NAME are merged into it (plus, for the reader, every file of tests/data, which is
# not copied into fuzz/corpus), and what the fuzzer finds stays there for the next run.
# Crashes, leaks, timeouts and allocations over the limit go to build-fuzz/out/NAME/artifacts/;
# the log to build-fuzz/out/NAME/fuzz-<date>.log. Exit status: libFuzzer's (non-zero = finding).
# FUZZ_BUILD_DIR overrides build-fuzz. Replay one input: build-fuzz/fuzz/fuzz_NAME FILE.
set -euo pipefail
cd "$(dirname "$0")/.."
if (($# < 2)); then
    echo "usage: scripts/fuzz.sh reader|shot|scene|frame_pattern SECONDS [libFuzzer options]" >&2
    exit 2
fi
name=$1
seconds=$2
shift 2
[ -d "fuzz/corpus/$name" ] || { echo "multirig: no harness '$name' (fuzz/corpus/$name)" >&2; exit 2; }
dir=${FUZZ_BUILD_DIR:-build-fuzz}

scripts/fuzz-build.sh "$dir" "fuzz_$name"

out="$dir/out/$name"
mkdir -p "$out/corpus" "$out/artifacts" "$out/tmp"
cp -n "fuzz/corpus/$name"/* "$out/corpus/"
if [ "$name" = reader ] && [ -d tests/data ]; then
    find tests/data -type f ! -name '*.md' ! -name LICENSE -exec cp -n {} "$out/corpus/" \;
fi
opts=(-rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 -print_final_stats=1)
[ -f "fuzz/dict/$name.dict" ] && opts+=(-dict="fuzz/dict/$name.dict")
# Mutating the 1-3 MB real files costs seconds per run; mutants are cut to 128 KiB (still their
# headers, offset tables and first chunks). Corpus files are cut on loading too; CI's replay
# (scripts/fuzz-ci.sh) runs them whole. A later -max_len given by the caller wins.
[ "$name" = reader ] && opts+=(-max_len=131072)
log="$out/fuzz-$(date +%Y%m%d-%H%M%S).log"
echo "multirig: fuzzing $name for ${seconds}s, log $log"
# The harness writes its input to a file under TMPDIR (fuzz/fuzz_input.h).
TMPDIR="$PWD/$out/tmp" "$dir/fuzz/fuzz_$name" "${opts[@]}" -max_total_time="$seconds" \
    -artifact_prefix="$out/artifacts/" "$@" "$out/corpus" >"$log" 2>&1 &&
    status=0 || status=$?
tail -n 25 "$log"
exit "$status"
