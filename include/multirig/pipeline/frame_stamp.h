// Frame stamps: what each written frame of a shot was made from, so that a rerun (a farm task,
// `multirig composite --skip-done`, `multirig farm submit --resume`) redoes only the frames that
// are missing or out of date, and so that `farm status` and the shot report can say what is done.
//
// A stamp is a JSON file per frame, `<shot dir>/<shot stem>.stamps/<frame, 4 digits>.json`
// (shot.json, frame 12 -> shot.stamps/0012.json), written under a temporary name and renamed
// AFTER every output of the frame is in place: a frame killed mid-way has neither outputs under
// their final names nor a stamp.
//
//   {"multirig_stamp": 1, "frame": 12, "shot": "<shot file>",
//    "key": {"version", "shot": <the shot file's JSON>, "engine", "inputs": [{path, size,
//    mtime_ns}]}, "outputs": [{path, size, mtime_ns}], "written_at": "2024-05-01T10:20:30.123Z",
//    "written_unix": <seconds>, "seconds": <wall time>, "threads", "host", "slurm": {"job_id",
//    "array_job_id", "array_task_id"} (in a Slurm job), "stats": CompositeStats::to_json(),
//    "warnings": [...], "read_fixes": "...", "qc": FrameQc::to_json() (stereo_qc.h)}
//
// A frame is done when its stamp's key equals the key computed now (same shot content, engine,
// tool version, every input's size and modification time) and every output it lists still has
// the size and modification time it had when written. Thread count is recorded, not compared:
// results do not depend on it.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "multirig/pipeline/frame_job.h"

namespace multirig {

/// `<shot dir>/<shot stem>.stamps`.
std::filesystem::path frame_stamp_folder(const std::string& shot_file);
/// The stamp of `frame` inside frame_stamp_folder (frame number as `####`).
std::filesystem::path frame_stamp_path(const std::string& shot_file, int frame);

/// The key of `frame` as it would be written now (inputs that do not exist get size -1).
/// Error naming the shot file when it cannot be read.
nlohmann::json frame_stamp_key(const Shot& shot, int frame, const FrameJobOptions& options);

/// Writes the stamp of a completed frame (`key` from frame_stamp_key before the frame ran, so
/// that an input changed while it ran makes the stamp stale). No-op when shot.file is empty.
void write_frame_stamp(const Shot& shot, const FrameResult& result, const nlohmann::json& key);

enum class StampState {
    Missing,  ///< no stamp (never written, or written by a run that did not finish)
    Stale,    ///< a stamp whose key or outputs no longer match (reason says which)
    Done,     ///< outputs current: --skip-done skips the frame
};
const char* to_string(StampState s);

struct StampCheck {
    StampState state = StampState::Missing;
    std::string reason;    ///< for Stale: what changed ("input fg.left.0001.exr changed")
    nlohmann::json stamp;  ///< the stamp read (null when Missing or damaged)
    bool damaged = false;  ///< Stale because the stamp is damaged: callers warn with `reason`
};

/// Compares `frame`'s stamp with its current key and outputs. A damaged stamp is Stale: one that
/// cannot be read through load_json_file (a FIFO, not JSON, too large), one whose fields used
/// later have the wrong type ("frame": "x"), or one that does not list every output the shot has
/// at `frame` ("outputs": []).
StampCheck check_frame_stamp(const Shot& shot, int frame, const FrameJobOptions& options);

}  // namespace multirig
