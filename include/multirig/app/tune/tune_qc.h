// The shot's stereo QC over the tune range, for the page's depth chart beside the keys' strip
// (docs/tune.md, "QC over the shot"): per frame, its QC figures and each blend's interval there,
// so that an artist sees where the depth budget breaks and keys the blend at those frames.
//
// A frame's QC is the newest of: its stamp, when current (the shot as saved composited it:
// frame_stamp.h, check_frame_stamp Done), and the last whole frame the session composited at it
// (with the values shown then). Either may be missing: the chart leaves the frame empty, and
// "Measure" composites the frames of the range with the page's values (tune_server.h).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multirig/pipeline/stereo_qc.h"

namespace multirig {

/// One frame's point of the chart.
struct TuneQcFrame {
    int frame = 0;
    std::optional<FrameQc> qc;
    std::string source;  ///< "stamp", "measured" or "" (none)
    /// Each blend at the frame: start, end and the parallax at its ends (p_near(start),
    /// p_far(end)) in % of the width.
    struct Blend {
        double start = 0, end = 0, p_start_pct = 0, p_end_pct = 0;
    };
    std::vector<Blend> blends;
};

/// {"frames": [{frame, source, qc: {parallax_pct, limits, within_limits, ...} or null,
/// blends: [{start, end, p_start_pct, p_end_pct}]}], "limits": the shot's}: FrameQc::to_json
/// without its histogram.
nlohmann::json tune_qc_json(const std::vector<TuneQcFrame>& frames, const QcLimits& limits);

}  // namespace multirig
