// Running the CLI as a measured child process: exit code, stderr, wall time and the kernel's peak
// resident set of that one child (wait4, as getrusage(RUSAGE_CHILDREN) gives), optionally sent a
// signal once it writes (farm preemption, Ctrl-C).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace multirig::test {

struct ChildRun {
    int exit_code = -1;  ///< 124 when killed past the timeout, 128 + N when ended by signal N
    std::string err;     ///< stderr
    double seconds = 0;
    double peak_mib = 0;
    bool signalled = false;  ///< run_signalled_while_writing: the signals were sent
};

/// Runs the built `multirig` with `args` (no shell in between; stdout to /dev/null). Killed with
/// SIGKILL past `timeout` seconds.
ChildRun run_measured(std::vector<std::string> args, int timeout);

/// Whether `dir` (recursively) holds a temporary output file of process `pid`
/// (".<stem>.tmp-<host>-<pid>-...", io/output_file.h).
bool holds_temporary(const std::filesystem::path& dir, int pid);

/// Runs the built `multirig` with `args` in `cwd` and, once it is writing (holds_temporary(cwd,
/// its pid): a temporary of an earlier run does not count),
/// sends it `signals` together: it is stopped (SIGSTOP) while they are sent and continued after,
/// so that all of them arrive before it runs on. The wait is for the work, not for a clock: the
/// signals come mid-write on any machine, however fast or loaded. `signalled` is false when the
/// run ended, or `timeout` passed, before a temporary appeared.
ChildRun run_signalled_while_writing(std::vector<std::string> args, const std::filesystem::path& cwd,
                                     const std::vector<int>& signals, int timeout);

}  // namespace multirig::test
