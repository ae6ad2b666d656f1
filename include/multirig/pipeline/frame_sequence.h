// A shot's frames composited in turn: the frame loop of `multirig composite` and Python's
// composite(), one loop for both.
//
// Each frame runs run_frame; with skip_done a frame whose stamp is current (frame_stamp.h) is kept
// as it is and its entry comes from the stamp. Every frame gives one entry of the --stats file:
// CompositeStats::to_json() with "frame", "seconds"."frame" (the frame's wall time) and
// "blends" (the blend settings it used) and "qc" (FrameQc::to_json, docs/qc.md); a kept frame's
// entry also has "skipped": true, its "qc" from the stamp.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/shot.h"

namespace multirig {

/// What the caller hears of the loop (each may be empty). `index` counts frames from 0 of
/// `count`.
struct FrameSequenceEvents {
    /// Before frame `frame` is looked at (its stamp, then its composite; may throw to stop the
    /// loop); its rows' progress goes to options.progress.
    std::function<void(int frame, size_t index, size_t count)> starting;
    /// A frame kept by skip_done.
    std::function<void(int frame, size_t index, size_t count)> skipped;
    /// A frame composited and written (its warnings are in `result`).
    std::function<void(const FrameResult& result, size_t index, size_t count)> done;
    /// A damaged stamp, found by skip_done (the frame is then composited).
    std::function<void(const std::string& message)> warn;
};

/// The --stats entry of a composited frame.
nlohmann::json frame_stats_entry(const Shot& shot, const FrameResult& result);

/// Composites `frames` of `shot` in order (run_frame with `options`); returns their --stats
/// entries. Throws what run_frame throws, after the frames before it are done.
nlohmann::json composite_frames(const Shot& shot, const std::vector<int>& frames,
                                const FrameJobOptions& options, bool skip_done,
                                const FrameSequenceEvents& events);

}  // namespace multirig
