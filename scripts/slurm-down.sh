#!/usr/bin/env bash
# Stops the cluster scripts/slurm-up.sh started from DIR: its jobs, then slurmd, slurmctld and
# munged, each by the pid in its pid file (and only if that process is still the daemon it names).
# Does nothing when none is running, so it is safe to call twice.
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 DIR" >&2; exit 2; }
dir=$(realpath -m "$1")
[ -f "$dir/slurm.conf" ] || exit 0
export SLURM_CONF=$dir/slurm.conf

running() {  # pid file, daemon name
    local pid
    [ -f "$1" ] || return 1
    pid=$(cat "$1" 2>/dev/null) || return 1
    [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ] && echo "$pid"
}

if running "$dir/slurmctld.pid" slurmctld >/dev/null; then
    scancel --full --quiet --user="$(id -un)" 2>/dev/null || true
fi
for daemon in slurmd:"$dir/slurmd.pid" slurmctld:"$dir/slurmctld.pid" \
    munged:"$dir/munge/munged.pid"; do
    name=${daemon%%:*}
    file=${daemon#*:}
    pid=$(running "$file" "$name") || continue
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do
        [ -d "/proc/$pid" ] || break
        sleep 0.1
    done
    [ -d "/proc/$pid" ] && kill -KILL "$pid" 2>/dev/null || true
    echo "slurm-down: stopped $name ($pid)"
done
