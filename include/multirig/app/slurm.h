// Talking to Slurm through its own commands (sbatch, squeue, sacct): no library, no daemon
// protocol, so that any Slurm a user's PATH and SLURM_CONF point at is the one used.
//
// Job ids are strings ("12"); an array task is "12_3". Thread safety: none needed (each call runs
// processes and returns).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace multirig {

/// Runs `sbatch --parsable ARGS... SCRIPT` and returns the job id it printed.
/// Error("sbatch", ...) when sbatch is not on PATH or refuses (its message in the error).
std::string sbatch_submit(const std::vector<std::string>& args, const std::string& script);

/// What Slurm knows of one task: `state` is Slurm's word (PENDING, RUNNING, COMPLETED, FAILED,
/// CANCELLED, TIMEOUT, OUT_OF_MEMORY, NODE_FAIL, ...), `reason` squeue's (JobHeldUser, ...).
struct SlurmTask {
    std::string state;
    std::string reason;
    int exit_code = -1;  ///< -1 unknown
};

struct SlurmTasks {
    std::map<std::string, SlurmTask> tasks;  ///< "12_3" (array tasks) or "12" -> state
    /// Which source answered: "sacct" (accounting), "squeue" (the controller's memory of recent
    /// jobs only, MinJobAge), or "" when neither (no Slurm on PATH, controller unreachable).
    std::string source;
    std::string note;  ///< why a source was not used, for the user
};

/// The states of every task of `job_ids`: sacct where accounting is enabled, else squeue
/// (`--states=all`, array tasks one by one). Never throws: a Slurm that cannot be asked gives
/// an empty answer and a note.
SlurmTasks slurm_tasks(const std::vector<std::string>& job_ids);

/// Expands sacct's and squeue's task ids: "12_3" -> {"12_3"}, "12_[0-2,5]" -> 12_0 12_1 12_2 12_5
/// ("%4" throttles dropped), "12" -> {"12"}.
std::vector<std::string> expand_task_ids(const std::string& id);

}  // namespace multirig
