// Running the CLI as a measured child process: exit code, stderr, wall time and the kernel's peak
// resident set of that one child (wait4, as getrusage(RUSAGE_CHILDREN) gives), optionally sent a
// signal part way (farm preemption, Ctrl-C).
#pragma once

#include <string>
#include <vector>

namespace multirig::test {

struct ChildRun {
    int exit_code = -1;  ///< 124 when killed past the timeout, 128 + N when ended by signal N
    std::string err;     ///< stderr
    double seconds = 0;
    double peak_mib = 0;
};

/// Runs the built `multirig` with `args` (no shell in between; stdout to /dev/null). Killed with
/// SIGKILL past `timeout` seconds. With `signal` > 0, sends it `signal_after` seconds after start.
ChildRun run_measured(std::vector<std::string> args, int timeout, int signal = 0,
                      double signal_after = 0);

}  // namespace multirig::test
