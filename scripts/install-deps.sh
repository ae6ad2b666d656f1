#!/usr/bin/env bash
# Installs the Debian 12 packages multirig needs, only those that are missing (fast on re-runs).
#   (no option): everything the tests need (scripts/test.sh)
#   --demo: only what building the CLI needs (scripts/demo.sh; `multirig tune` is in the CLI, so
#           cpp-httplib is too)
#   --fuzz: everything, and clang with its libFuzzer/sanitizer runtimes (scripts/fuzz.sh)
set -euo pipefail
packages=(cmake g++ make pkg-config libopenexr-dev libimath-dev libtbb-dev libcli11-dev
          nlohmann-json3-dev libpng-dev libdeflate-dev libopencolorio-dev libcpp-httplib-dev)
if [ "${1:-}" != --demo ]; then
    packages+=(libgtest-dev libbenchmark-dev openimageio-tools slurm-wlm slurm-client munge
               chromium chromium-driver python3-selenium python3-dev pybind11-dev python3-numpy
               python3-pytest python3-tqdm)
fi
if [ "${1:-}" = --fuzz ]; then
    packages+=(clang libclang-rt-14-dev)
fi
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "multirig: installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
