#!/bin/sh
# The benchmark of design.md 8 / issue 5, exactly as measured for docs/engines.md.
# Usage: scripts/bench.sh [BUILD_DIR] [WORK_DIR]
#   BUILD_DIR: a Release build (default build); WORK_DIR: renders, outputs, JSON (default
#   /tmp/multirig-bench). Needs oiiotool on PATH (else add --no-oiiotool below).
# Every configuration runs in its own child process (peak memory is its own). Prints tables of
# seconds, ratios, the paper's statistics and peak memory; writes WORK_DIR/bench.json.
set -eu
BUILD=${1:-build}
WORK=${2:-/tmp/multirig-bench}
MR="$BUILD/multirig"
mkdir -p "$WORK"
uptime  # other processes share the cores: record the load

# Four deep inputs per scene (fg/bg x left/right), the paper's size.
for scene in castle fog smoke; do
    [ -f "$WORK/$scene/bg.right.exr" ] || "$MR" render --scene "$scene" --size 2048x858 -o "$WORK/$scene"
done
# The same castle four and eight times as tall, for the peak-memory comparison (streaming: flat).
[ -f "$WORK/castle-tall/bg.right.exr" ] || "$MR" render --scene castle --size 2048x3432 -o "$WORK/castle-tall"
[ -f "$WORK/castle-taller/bg.right.exr" ] || "$MR" render --scene castle --size 2048x6864 -o "$WORK/castle-taller"

# Engines (composite only, inputs in memory), whole composites read to write, CompositeDeepScanLine
# (each input alone, and both rigs of one eye), oiiotool --flatten; 1 and 2 threads. reference and
# march (per-ray root finding) are measured at 2 threads only: add --engines reference,... and
# --slow-engines-every-thread-count to time them everywhere.
"$MR" bench "$WORK/castle" "$WORK/fog" \
    --engines march,quadtree,splat,auto --frame-engines auto,quadtree,splat \
    --threads 1,2 --memory "$WORK/castle" "$WORK/castle-tall" \
    --scratch "$WORK/out" --json "$WORK/bench.json"
# What the blend options cost (design.md 3.6), each against the defaults in the same run.
"$MR" bench "$WORK/castle" "$WORK/fog" --engines quadtree,auto --frame-engines auto \
    --threads 1,2 --no-oiiotool --blend-variants nearest/false,linear/false,nearest/true \
    --scratch "$WORK/out"
# The dense smoke (~20 volume samples per pixel in the blend): the fast engines only.
"$MR" bench "$WORK/smoke" --engines splat --frame-engines auto --threads 1,2 --no-oiiotool \
    --memory "$WORK/castle" "$WORK/castle-taller" --scratch "$WORK/out"
uptime

# Whole processes: multirig composite against CompositeDeepScanLine flattening the four inputs.
python3 bench/process_ratio.py "$BUILD" "$WORK/out/castle/frame-auto.shot.json" "$WORK/castle"
# Flatten of the Weta passes against CompositeDeepScanLine, in one binary, then as processes.
for t in 1 2; do
    "$BUILD/bench/flatten_bench" --threads=$t --benchmark_min_time=0.5 --keep-padded="$WORK/padded" |
        grep -E 'ratio|original_files'
done
for t in 1 2; do
    /usr/bin/time -f "multirig flatten, threads $t: %e s, %M KiB" "$MR" flatten \
        "$WORK"/padded/padded0.exr "$WORK"/padded/padded1.exr "$WORK"/padded/padded2.exr \
        -o "$WORK/out/flatten.exr" --threads $t
    /usr/bin/time -f "CompositeDeepScanLine, threads $t: %e s, %M KiB" \
        "$BUILD/bench/cdsl_flatten_bench" "$WORK/out/cdsl.exr" "$WORK"/padded/padded0.exr \
        "$WORK"/padded/padded1.exr "$WORK"/padded/padded2.exr --threads=$t
done
uptime

# Profile (small size, one thread): where the time goes in the quadtree and splat engines.
if command -v valgrind >/dev/null 2>&1; then
    [ -f "$WORK/castle-small/bg.right.exr" ] || "$MR" render --scene castle --size 512x215 -o "$WORK/castle-small"
    for engine in quadtree splat; do
        valgrind --tool=callgrind --callgrind-out-file="$WORK/callgrind.$engine.out" \
            "$MR" bench --child "{\"kind\":\"engine\",\"dir\":\"$WORK/castle-small\",\"scratch\":\"$WORK/out\",\"engine\":\"$engine\",\"threads\":1,\"quadtree_depth\":7}" >/dev/null 2>&1
        callgrind_annotate "$WORK/callgrind.$engine.out" 2>/dev/null | head -30
    done
fi
