// The thread knob (base/threads.h): the cgroup CPU quota read from fake cgroup trees (v1 and v2),
// and the allowance never above the affinity mask.
#include "multirig/base/threads.h"

#include <gtest/gtest.h>

#include <fstream>

#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {
void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text << "\n";
}
}  // namespace

TEST(CgroupQuota, V2CpuMaxRoundsUpAndTheSmallestOnThePathWins) {
    test::TempDir root;
    write(root.path() / "farm/cpu.max", "max 100000");
    write(root.path() / "farm/job42/cpu.max", "150000 100000");  // 1.5 CPUs -> 2
    EXPECT_EQ(cgroup_cpu_quota("0::/farm/job42\n", root.path()), 2);
    write(root.path() / "farm/cpu.max", "100000 100000");  // the parent allows one
    EXPECT_EQ(cgroup_cpu_quota("0::/farm/job42\n", root.path()), 1);
}

TEST(CgroupQuota, V2UnifiedMountBesideV1Controllers) {
    test::TempDir root;
    write(root.path() / "unified/slot/cpu.max", "300000 100000");
    EXPECT_EQ(cgroup_cpu_quota("4:memory:/x\n0::/slot\n", root.path()), 3);
}

TEST(CgroupQuota, V1CfsQuota) {
    test::TempDir root;
    write(root.path() / "cpu,cpuacct/slurm/uid_0/job_7/cpu.cfs_quota_us", "50000");
    write(root.path() / "cpu,cpuacct/slurm/uid_0/job_7/cpu.cfs_period_us", "100000");
    EXPECT_EQ(cgroup_cpu_quota("3:cpu,cpuacct:/slurm/uid_0/job_7\n", root.path()), 1);
    write(root.path() / "cpu/a/cpu.cfs_quota_us", "-1");  // unlimited
    write(root.path() / "cpu/a/cpu.cfs_period_us", "100000");
    EXPECT_EQ(cgroup_cpu_quota("1:cpu:/a\n", root.path()), 0);
}

TEST(CgroupQuota, NoQuotaAndGarbageMeanNone) {
    test::TempDir root;
    EXPECT_EQ(cgroup_cpu_quota("0::/\n", root.path()), 0);
    write(root.path() / "cpu.max", "garbage");
    EXPECT_EQ(cgroup_cpu_quota("0::/\nnot a line\n", root.path()), 0);
    EXPECT_EQ(cgroup_cpu_quota("", root.path()), 0);
}

TEST(Threads, AllowanceWithinTheAffinityMask) {
    EXPECT_GE(cpu_allowance(), 1);
    EXPECT_LE(cpu_allowance(), affinity_cpus());
    EXPECT_EQ(resolve_threads(5), 5);
    EXPECT_EQ(resolve_threads(0), cpu_allowance());
}

}  // namespace multirig
