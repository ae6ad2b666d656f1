#!/usr/bin/env bash
# Installs the Debian 12 packages multirig needs, only those that are missing (fast on re-runs).
set -euo pipefail
packages=(cmake g++ make pkg-config libopenexr-dev libimath-dev libtbb-dev libcli11-dev
          nlohmann-json3-dev libpng-dev libgtest-dev libbenchmark-dev openimageio-tools
          slurm-wlm slurm-client munge chromium)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "multirig: installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
