#!/usr/bin/env bash
# Command two: install, build, run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
dir=${MULTIRIG_BUILD_DIR:-build}
# Configured with everything on: a folder that scripts/demo.sh made holds the CLI alone.
scripts/build.sh "$dir" -DMULTIRIG_TESTS=ON -DMULTIRIG_BENCH=ON -DMULTIRIG_PYTHON=ON "$@"
# The farm tests need a real Slurm: a one-node cluster of plain processes, its state under the
# build folder, stopped when the tests end (however they end). Without it they are skipped
# (.ci/run sets MULTIRIG_REQUIRE_FARM=1, which makes that a failure).
slurm_dir="$dir/slurm"
trap 'scripts/slurm-down.sh "$slurm_dir" >/dev/null 2>&1 || true' EXIT
if slurm_env=$(scripts/slurm-up.sh "$slurm_dir"); then
    eval "$slurm_env"
else
    echo "multirig: Slurm did not start; the farm tests will be skipped" >&2
fi
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" --timeout 600
