#!/usr/bin/env bash
# Starts a one-node Slurm cluster as plain processes (munged, slurmctld, slurmd) for the farm tests:
#
#   eval "$(scripts/slurm-up.sh DIR)"    # prints: export SLURM_CONF=DIR/slurm.conf
#   ...                                  # sbatch, squeue, multirig farm ... use that cluster
#   scripts/slurm-down.sh DIR
#
# The configuration is scripts/slurm/slurm.conf.in with this machine's host name, CPUs and memory
# and two free ports; state, spool, logs and munge's socket and key live under DIR, so that nothing
# of the machine's own (/etc/slurm, /etc/munge, /run/munge) is used or changed. A cluster already
# running from DIR is stopped first, so a re-run starts clean. Must run as root (slurmd starts the
# jobs as their users). Exit 1 with the daemons' log tails when the node does not come up.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 1 ] || { echo "usage: $0 DIR" >&2; exit 2; }
dir=$(realpath -m "$1")
for p in munged mungekey slurmctld slurmd sinfo; do
    command -v "$p" >/dev/null ||
        { echo "slurm-up: $p not found (scripts/install-deps.sh installs it)" >&2; exit 1; }
done
[ "$(id -u)" -eq 0 ] ||
    { echo "slurm-up: must run as root (slurmd starts jobs as their users)" >&2; exit 1; }

"$here/slurm-down.sh" "$dir" >&2
rm -rf "$dir"
mkdir -p "$dir"/{state,spool,log,munge}
chmod 700 "$dir/munge"
: >"$dir/plugstack.conf"

# Two free TCP ports near a base that depends on DIR (two clusters on one machine rarely collide).
port_free() { [ -z "$(ss -Htln "sport = :$1")" ]; }
base=$((20000 + $(printf '%s' "$dir" | cksum | cut -d' ' -f1) % 20000))
pick_port() {
    local p=$1
    while ! port_free "$p"; do p=$((p + 1)); done
    echo "$p"
}
ctld_port=$(pick_port "$base")
slurmd_port=$(pick_port $((ctld_port + 1)))

host=$(hostname -s)
cpus=$(nproc --all)
memory_mb=$(($(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 * 9 / 10))
sed -e "s|@DIR@|$dir|g" -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" \
    -e "s|@MEMORY_MB@|$memory_mb|g" -e "s|@CTLD_PORT@|$ctld_port|g" \
    -e "s|@SLURMD_PORT@|$slurmd_port|g" -e "s|@USER@|$(id -un)|g" \
    "$here/slurm/slurm.conf.in" >"$dir/slurm.conf"
export SLURM_CONF=$dir/slurm.conf

dump_logs() {
    for f in "$dir"/munge/munged.log "$dir"/log/slurmctld.log "$dir"/log/slurmd.log; do
        [ -f "$f" ] && { echo "--- $f" >&2; tail -n 20 "$f" >&2; }
    done
    return 0
}

mungekey --create --keyfile="$dir/munge/munge.key" 2>/dev/null ||
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$dir/munge/munge.key"
munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed" || { dump_logs; exit 1; }
slurmctld -c -f "$SLURM_CONF" || { dump_logs; exit 1; }
slurmd -c -f "$SLURM_CONF" -N "$host" || { dump_logs; exit 1; }

# Up when the node is idle (slurmd registered with slurmctld).
for _ in $(seq 1 60); do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n1 || true)
    if [ "$state" = idle ]; then
        echo "slurm-up: one-node cluster up ($host, $cpus CPUs, ports $ctld_port/$slurmd_port," \
            "$dir)" >&2
        echo "export SLURM_CONF=$SLURM_CONF"
        exit 0
    fi
    sleep 0.5
done
echo "slurm-up: the node did not become idle (state '${state:-none}')" >&2
dump_logs
exit 1
