// The one thread knob (design.md 5): a count where 0 means "the process's CPU allowance".
//
// The allowance is what this process may really run on, not the machine's core count: the CPU
// affinity mask (taskset, Slurm's task binding) lowered by the cgroup CPU quota where one is set
// (cgroup v2 `cpu.max`, v1 `cpu.cfs_quota_us` / `cpu.cfs_period_us`, on the process's own cgroup
// and its ancestors), rounded up to whole CPUs. A farm slot gives a task fewer cores than its host.
//
// The library takes a resolved count (or runs inside the caller's oneTBB arena) and never changes
// process-wide state: no tbb::global_control, no OpenEXR global pool size. Only the application
// (the CLI's main, a host application) may size those, once.
//
// Thread safety: every function here may be called from any thread.
#pragma once

#include <filesystem>
#include <string>

namespace multirig {

/// The CPUs the affinity mask of this process allows (at least 1).
int affinity_cpus();

/// The CPU quota of the cgroup a process is in, in whole CPUs rounded up, or 0 when none is set.
/// `proc_cgroup` is the text of /proc/<pid>/cgroup; `cgroup_root` the cgroup mount point
/// (/sys/fs/cgroup: v2 unified at the root or at `unified/`, v1 controllers at `cpu/` or
/// `cpu,cpuacct/`). The smallest quota on the path from the process's cgroup to the root wins.
int cgroup_cpu_quota(const std::string& proc_cgroup, const std::filesystem::path& cgroup_root);

/// min(affinity_cpus(), the cgroup quota of this process where set): read once per process.
int cpu_allowance();

/// requested > 0: requested; otherwise cpu_allowance().
int resolve_threads(int requested);

}  // namespace multirig
