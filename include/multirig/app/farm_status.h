// Where each frame of a shot stands (`multirig farm status`, `farm submit --resume`, the report).
//
// The frame's stamp decides first (pipeline/frame_stamp.h): a current stamp is Done, whatever
// the scheduler says. Otherwise the latest submission of the job folder that holds the frame
// (app/farm_job.h) names its array task, and the task's state comes from sacct where the cluster
// has accounting, else from squeue (jobs the controller still remembers), and from the exit
// status job.sh writes beside the task's log:
//
//   Queued / Running   its task is pending / running
//   Failed             its task ended with a non-zero status, or was killed (TIMEOUT,
//                      OUT_OF_MEMORY, NODE_FAIL, cancelled after it started)
//   Stale              a stamp that no longer matches (inputs or shot changed, output replaced)
//   Missing            never submitted, or its task never ran (cancelled while pending)
//
// `farm submit --resume` resubmits Failed, Stale and Missing frames.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/shot.h"

namespace multirig {

enum class FrameState { Done, Running, Queued, Failed, Stale, Missing };
const char* to_string(FrameState s);

struct FrameStatus {
    int frame = 0;
    FrameState state = FrameState::Missing;
    std::string detail;    ///< one line for people ("task 12_1 exit 2: <its last log line>")
    std::string task;      ///< the Slurm array task that had the frame last ("12_1"), or ""
    std::string log;       ///< that task's log file, or ""
    nlohmann::json stamp;  ///< the frame's stamp when one was read (Done, Stale), else null
};

struct ShotStatus {
    std::string shot;
    std::vector<FrameStatus> frames;  ///< in frame order
    std::string scheduler;            ///< "sacct", "squeue" or "" (not asked / not reachable)
    std::string scheduler_note;       ///< why sacct or squeue could not answer

    std::vector<int> frames_in(std::initializer_list<FrameState> states) const;
    /// What `farm submit --resume` submits: Failed, Stale and Missing frames.
    std::vector<int> to_redo() const;
};

/// The frames a shot's status and report cover when none are given: those of the job folder's
/// submissions, else those with a stamp, else frame 0 when the shot has no frame pattern.
std::vector<int> shot_frames(const Shot& shot, const std::filesystem::path& job_folder);

/// The status of `frames` (see above). `job_folder` may not exist (then no scheduler is asked).
ShotStatus shot_status(const Shot& shot, const std::vector<int>& frames,
                       const std::filesystem::path& job_folder);

/// A summary line, the frames per state as ranges, and a line per frame that is not Done.
std::string status_text(const ShotStatus& status);
nlohmann::json status_json(const ShotStatus& status);

}  // namespace multirig
