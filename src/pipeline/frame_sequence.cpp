#include "multirig/pipeline/frame_sequence.h"

#include "multirig/pipeline/frame_stamp.h"

namespace multirig {

namespace {

// The blends of `frame`, its keys evaluated.
nlohmann::json blends_json(const Shot& shot, int frame) {
    nlohmann::json blends = nlohmann::json::array();
    for (const BlendSettings& b : shot_values_at(shot, frame).blends)
        blends.push_back(blend_settings_json(b));
    return blends;
}

// skip_done: the entry of a frame whose stamp is current, from the stamp; null otherwise.
nlohmann::json kept_entry(const Shot& shot, int frame, const FrameJobOptions& options,
                          const FrameSequenceEvents& events) {
    const StampCheck done = check_frame_stamp(shot, frame, options);
    if (done.damaged && events.warn) events.warn(done.reason);
    if (done.state != StampState::Done) return nullptr;
    nlohmann::json entry = done.stamp["stats"];
    entry["frame"] = frame;
    entry["seconds"]["frame"] = done.stamp["seconds"];
    entry["blends"] = blends_json(shot, frame);
    if (done.stamp.contains("qc")) entry["qc"] = done.stamp["qc"];
    if (done.stamp.contains("rigs")) entry["rigs"] = done.stamp["rigs"];
    entry["skipped"] = true;
    return entry;
}

}  // namespace

nlohmann::json frame_stats_entry(const Shot& shot, const FrameResult& result) {
    nlohmann::json entry = result.stats.to_json();
    entry["frame"] = result.frame;
    entry["seconds"]["frame"] = result.seconds;  // beside the stages' times (CompositeStats)
    entry["blends"] = blends_json(shot, result.frame);
    if (result.qc) entry["qc"] = result.qc->to_json();
    entry["rigs"] = result.rigs.to_json();
    return entry;
}

nlohmann::json composite_frames(const Shot& shot, const std::vector<int>& frames,
                                const FrameJobOptions& options, bool skip_done,
                                const FrameSequenceEvents& events) {
    nlohmann::json entries = nlohmann::json::array();
    for (size_t i = 0; i < frames.size(); ++i) {
        if (events.starting) events.starting(frames[i], i, frames.size());
        if (skip_done) {
            nlohmann::json kept = kept_entry(shot, frames[i], options, events);
            if (!kept.is_null()) {
                entries.push_back(std::move(kept));
                if (events.skipped) events.skipped(frames[i], i, frames.size());
                continue;
            }
        }
        const FrameResult r = run_frame(shot, frames[i], options);
        if (events.done) events.done(r, i, frames.size());
        entries.push_back(frame_stats_entry(shot, r));
    }
    return entries;
}

}  // namespace multirig
