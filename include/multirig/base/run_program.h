// Running an external program (the farm's sbatch, squeue, sacct) and reading what it printed.
//
// No shell: argv[0] is searched on PATH and the arguments are passed as they are, so that file
// names with spaces or quotes need no escaping. Thread safety: may be called from any thread; the
// child inherits the environment.
#pragma once

#include <string>
#include <vector>

namespace multirig {

struct ProgramRun {
    int exit_code = -1;  ///< the program's exit status; 128 + signal when killed
    std::string out;     ///< stdout
    std::string err;     ///< stderr
};

/// True when `program` (a name without '/') is an executable on PATH, or a path that is one.
bool program_on_path(const std::string& program);

/// Runs argv and waits for it, killing it past `timeout_seconds` (exit_code 124 then).
/// Error(argv[0], "not found on PATH") when it cannot be started.
ProgramRun run_program(const std::vector<std::string>& argv, int timeout_seconds = 60);

}  // namespace multirig
