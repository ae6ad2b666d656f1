// The shot's QC over the tune range (tune_qc.h): each frame's figures, from this session's
// composites or the frame's stamp, and each blend's interval at the frame.
#include "multirig/app/tune/tune_qc.h"

#include <algorithm>

#include "multirig/app/tune/tune_session.h"
#include "multirig/base/error.h"
#include "multirig/blend/blend_analysis.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig {

using nlohmann::json;

namespace {
// The chart's frames: the whole range, or this many spread evenly over it (a chart is a few
// hundred pixels wide; every frame's stamp and headers are read).
constexpr size_t kChartFramesMax = 400;
}  // namespace

json tune_qc_json(const std::vector<TuneQcFrame>& frames, const QcLimits& limits) {
    json out = json::array();
    for (const TuneQcFrame& f : frames) {
        json qc = nullptr;
        if (f.qc) {
            qc = f.qc->to_json();
            qc.erase("histogram");
            qc.erase("content");
        }
        json blends = json::array();
        for (const TuneQcFrame::Blend& b : f.blends)
            blends.push_back({{"start", b.start},
                              {"end", b.end},
                              {"p_start_pct", b.p_start_pct},
                              {"p_end_pct", b.p_end_pct}});
        out.push_back({{"frame", f.frame}, {"source", f.source}, {"qc", qc}, {"blends", blends}});
    }
    return {{"frames", out}, {"limits", limits.to_json()}};
}

std::vector<int> TuneSession::qc_chart_frames() const {
    const std::vector<int>& all = frames();
    if (all.size() <= kChartFramesMax) return all;
    std::vector<int> out;
    for (size_t i = 0; i < kChartFramesMax; ++i)
        out.push_back(all[i * (all.size() - 1) / (kChartFramesMax - 1)]);
    return out;
}

// This session's last whole frame at `frame` (the values shown then), else the frame's stamp
// when it is current (the shot as saved).
void TuneSession::frame_qc(int frame, TuneQcFrame& out) const {
    {
        std::lock_guard lock(histogram_mutex_);
        if (const auto m = measured_.find(frame); m != measured_.end()) {
            out.qc = m->second;
            out.source = "measured";
            return;
        }
    }
    try {
        const StampCheck s = check_frame_stamp(*file_shot_, frame, options_);
        if (s.state != StampState::Done || !s.stamp.contains("qc")) return;
        out.qc = frame_qc_from_json(s.stamp.at("qc"), "stamp");
        out.source = "stamp";
    } catch (const Error&) {
        // A stamp that cannot be read is no QC (farm status names it).
    }
}

// The blends at `frame` (the page's values, its keys evaluated there) and the parallax at their
// ends; none when the frame's renders or values fail.
void TuneSession::frame_blends(int frame, const std::vector<BlendSettings>& blends,
                               const std::vector<ShotKey>& keys, TuneQcFrame& out) const {
    try {
        const std::shared_ptr<const Shot> at = frames_->frame_shot(frame);
        Shot s = *at;
        s.blends = blends;
        s.keys = keys;
        const std::vector<BlendSettings> here = shot_values_at(s, frame).blends;
        const Camera& camera = shot_camera(*at);
        const std::vector<Rig> rigs = at->rig_list();
        validate_blends(camera, rigs, here, true, "");
        const ShotAnalysis a = analyze_shot(camera, rigs, here, 8);
        for (size_t m = 0; m < here.size(); ++m)
            out.blends.push_back({here[m].start, here[m].end,
                                  100 * a.curves[m].p_start / camera.width,
                                  100 * a.curves[m].p_end / camera.width});
    } catch (const Error&) {
        out.blends.clear();
    }
}

std::vector<TuneQcFrame> TuneSession::qc_frames(const std::vector<BlendSettings>& blends,
                                                const std::vector<ShotKey>& keys) const {
    std::vector<TuneQcFrame> out;
    for (const int f : qc_chart_frames()) {
        TuneQcFrame p;
        p.frame = f;
        frame_qc(f, p);
        frame_blends(f, blends, keys, p);
        out.push_back(std::move(p));
    }
    return out;
}

}  // namespace multirig
