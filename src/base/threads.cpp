#include "multirig/base/threads.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

namespace multirig {
namespace fs = std::filesystem;

namespace {

std::string read_first_line(const fs::path& p) {
    std::ifstream in(p);
    std::string line;
    std::getline(in, line);
    return line;
}

int cpus_of(double quota, double period) {
    if (quota <= 0 || period <= 0) return 0;
    return std::max(1, int(std::ceil(quota / period - 1e-9)));
}

// cgroup v2: "max 100000" (no limit) or "150000 100000".
int v2_quota(const fs::path& dir) {
    std::istringstream in(read_first_line(dir / "cpu.max"));
    std::string quota;
    double period = 0;
    if (!(in >> quota >> period) || quota == "max") return 0;
    return cpus_of(std::atof(quota.c_str()), period);
}

// cgroup v1: cpu.cfs_quota_us is -1 when unlimited.
int v1_quota(const fs::path& dir) {
    const std::string q = read_first_line(dir / "cpu.cfs_quota_us");
    const std::string p = read_first_line(dir / "cpu.cfs_period_us");
    if (q.empty() || p.empty()) return 0;
    return cpus_of(std::atof(q.c_str()), std::atof(p.c_str()));
}

// The smallest non-zero quota from `leaf` (relative to `mount`) up to the mount itself.
template <class Quota>
int smallest_on_path(const fs::path& mount, const std::string& leaf, Quota quota) {
    int best = 0;
    fs::path rel = fs::path(leaf).relative_path();
    while (true) {
        const int q = quota(mount / rel);
        if (q > 0) best = best > 0 ? std::min(best, q) : q;
        if (rel.empty()) break;
        rel = rel.parent_path();
    }
    return best;
}

bool has_controller(const std::string& list, const std::string& name) {
    std::istringstream in(list);
    std::string c;
    while (std::getline(in, c, ','))
        if (c == name) return true;
    return false;
}

}  // namespace

int affinity_cpus() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
    return std::max(1u, std::thread::hardware_concurrency());
}

int cgroup_cpu_quota(const std::string& proc_cgroup, const fs::path& cgroup_root) {
    int best = 0;
    auto take = [&](int q) {
        if (q > 0) best = best > 0 ? std::min(best, q) : q;
    };
    std::istringstream lines(proc_cgroup);
    std::string line;
    while (std::getline(lines, line)) {
        // "hierarchy-id:controller-list:path"; v2 is "0::path".
        const size_t a = line.find(':'), b = line.find(':', a + 1);
        if (a == std::string::npos || b == std::string::npos) continue;
        const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
        if (controllers.empty()) {
            for (const fs::path& mount : {cgroup_root, cgroup_root / "unified"})
                take(smallest_on_path(mount, path, v2_quota));
        } else if (has_controller(controllers, "cpu")) {
            for (const char* dir : {"cpu", "cpu,cpuacct", "cpuacct,cpu"})
                take(smallest_on_path(cgroup_root / dir, path, v1_quota));
        }
    }
    return best;
}

int cpu_allowance() {
    static const int allowance = [] {
        std::ifstream in("/proc/self/cgroup");
        std::stringstream text;
        text << in.rdbuf();
        const int quota = cgroup_cpu_quota(text.str(), "/sys/fs/cgroup");
        const int affinity = affinity_cpus();
        return quota > 0 ? std::min(affinity, quota) : affinity;
    }();
    return allowance;
}

int resolve_threads(int requested) { return requested > 0 ? requested : cpu_allowance(); }

}  // namespace multirig
