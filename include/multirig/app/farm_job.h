// A shot on a Slurm farm (design.md 10): its frames cut into chunks, one job-array task per chunk,
// each running
//
//     multirig composite SHOT --frames <chunk> --skip-done --threads 0
//
// (threads = the task's CPU allowance: the affinity mask Slurm's task binding sets from
// --cpus-per-task, and the cgroup quota; exit 0 only when every frame of the chunk was written or
// was already done), and a collect job, dependent on the array (afterany), that writes
// `farm status` and the shot report. Everything lives in the job folder `<shot dir>/<job name>/`:
//
//     job.sh              the array script of the latest submission (sbatch directives inside:
//                         `sbatch job.sh` resubmits it by hand; docs/farm.md adapts it to other
//                         farm schedulers)
//     collect.sh          the collect job
//     submissions.json    every submission: array and collect job ids, its chunks in array-index
//                         order, the shot's frames, the time
//     logs/<job>_<task>.out, .exit   each task's log and exit status (job.sh writes the latter)
//     report/index.html   the shot report (written by the collect job)
//
// Frames are redone only when needed because every frame has a stamp (pipeline/frame_stamp.h).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace multirig {

/// A run of frames one task composites: consecutive frames of the shot's frame list with one step.
struct FrameChunk {
    std::vector<int> frames;
    /// "A", "A-B" or "A-BxSTEP" (what `composite --frames` takes).
    std::string range() const;
};

/// Cuts a sorted frame list into chunks of at most `chunk_size` frames, each one --frames range:
/// a chunk ends where the step between frames changes (a resume's missing frames 1 2 5 -> 1-2, 5).
std::vector<FrameChunk> make_chunks(const std::vector<int>& frames, int chunk_size);

/// "1-6", "1-2, 5, 7-9" (a frame list for people; "none" when empty).
std::string frame_list_text(const std::vector<int>& frames);

/// The default job name: the shot file's stem plus "-farm" ("sh010.json" -> "sh010-farm").
std::string default_job_name(const std::string& shot_file);
/// `<shot dir>/<job name>`.
std::filesystem::path farm_job_folder(const std::string& shot_file, const std::string& job_name);

struct FarmJobSpec {
    std::string shot;  ///< the shot file (made absolute by submit)
    std::string job_name;
    std::string frames;              ///< the shot's frames as --frames text ("" = one frame)
    std::vector<FrameChunk> chunks;  ///< the tasks, in array-index order
    int cpus_per_task = 1;
    std::string mem;        ///< sbatch --mem ("" = the cluster's default)
    std::string partition;  ///< "" = the default partition
    int max_running = 0;    ///< array throttle (%K); 0 = none
    bool hold = false;      ///< submit held (release with `scontrol release ID`)
    std::string multirig;   ///< the binary the tasks run (absolute)
};

/// Error naming the option unless every text of `spec` may go into a job script: no control
/// character (a newline would add a line: an #SBATCH directive) and no '"' in any; the partition
/// Slurm's name characters (letters, digits, '_', '-', '.', ','), the memory a size (8G). The
/// rest is quoted where the scripts use it. submit_farm_job calls it before writing anything.
void check_farm_spec(const FarmJobSpec& spec);

/// The sbatch job-array script of `spec` for the job folder `folder`.
std::string array_job_script(const FarmJobSpec& spec, const std::filesystem::path& folder);
/// The collect job's script: `farm status` into its log, then the report into folder/report.
std::string collect_job_script(const FarmJobSpec& spec, const std::filesystem::path& folder);

struct FarmSubmission {
    std::string array_job_id;  ///< "" for a dry run
    std::string collect_job_id;
    std::vector<FrameChunk> chunks;
    std::string frames;        ///< the shot's frames (as FarmJobSpec::frames)
    std::string submitted_at;  ///< UTC, ISO 8601
    nlohmann::json to_json() const;
    static FarmSubmission from_json(const nlohmann::json& j);
};

/// submissions.json of a job folder, oldest first ([] when there is none). Error naming the file
/// when it is damaged.
std::vector<FarmSubmission> read_submissions(const std::filesystem::path& folder);

/// Writes job.sh and collect.sh into the job folder (made as needed) and, unless `dry_run`,
/// submits the array (`sbatch --parsable [--hold] job.sh`) and the collect job
/// (`--dependency=afterany:ID`), and appends the submission to submissions.json.
/// Error("sbatch", ...) when sbatch is missing or refuses.
FarmSubmission submit_farm_job(const FarmJobSpec& spec, bool dry_run);

}  // namespace multirig
