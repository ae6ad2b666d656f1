#include "multirig/pipeline/shot_qc.h"

#include <algorithm>
#include <cmath>

#include "multirig/base/error.h"
#include "multirig/pipeline/frame_session.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig {

namespace {

// The figures of a current stamp, or none (no stamp, stale, written before the QC, damaged).
std::optional<FrameQc> stamped_qc(const Shot& shot, int frame, const FrameJobOptions& options) {
    const StampCheck check = check_frame_stamp(shot, frame, options);
    if (check.state != StampState::Done || !check.stamp.contains("qc")) return std::nullopt;
    try {
        return frame_qc_from_json(check.stamp["qc"], frame_stamp_path(shot.file, frame).string());
    } catch (const Error&) {
        return std::nullopt;  // a damaged figure: measured again
    }
}

}  // namespace

bool ShotQc::within_limits() const {
    return std::all_of(frames.begin(), frames.end(),
                       [](const FrameQcEntry& f) { return f.qc.within_limits(); });
}

nlohmann::json ShotQc::to_json() const {
    nlohmann::json list = nlohmann::json::array(), outside = nlohmann::json::array();
    double lo = QcLimits::kNone, hi = QcLimits::kNone;
    for (const FrameQcEntry& f : frames) {
        list.push_back({{"frame", f.frame},
                        {"from", f.from_stamp ? "stamp" : "composite"},
                        {"qc", f.qc.to_json()}});
        if (!f.qc.within_limits()) outside.push_back(f.frame);
        if (std::isfinite(f.qc.pct.min))
            lo = std::isfinite(lo) ? std::min(lo, f.qc.pct.min) : f.qc.pct.min;
        if (std::isfinite(f.qc.pct.max))
            hi = std::isfinite(hi) ? std::max(hi, f.qc.pct.max) : f.qc.pct.max;
    }
    const auto number = [](double v) {
        return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
    };
    return {{"limits", limits.to_json()},
            {"within_limits", within_limits()},
            {"frames_outside", outside},
            {"parallax_pct", {{"min", number(lo)}, {"max", number(hi)}}},
            {"frames", list}};
}

ShotQc shot_qc(const Shot& shot, const std::vector<int>& frames, const FrameJobOptions& options,
               const std::function<void(int, size_t, size_t)>& starting) {
    ShotQc out;
    out.limits = shot.qc;
    for (size_t i = 0; i < frames.size(); ++i) {
        if (starting) starting(frames[i], i, frames.size());
        FrameQcEntry entry;
        entry.frame = frames[i];
        if (std::optional<FrameQc> q = stamped_qc(shot, frames[i], options)) {
            entry.from_stamp = true;
            entry.qc = std::move(*q);
        } else {
            FrameSession session(shot, frames[i], options, SessionRows::Stream);
            FrameResult r = session.measure_qc();
            entry.qc = std::move(*r.qc);
            entry.warnings = std::move(r.warnings);
        }
        out.frames.push_back(std::move(entry));
    }
    return out;
}

}  // namespace multirig
