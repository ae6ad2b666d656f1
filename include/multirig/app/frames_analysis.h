// `multirig analyze --frames A-B`: a shot's blends and rigs over its frames (docs/shot-file.md,
// "Keys"): per frame, each blend interval, the composite's parallax at mid-blend and each rig's
// values and parallax at the blend's ends; as a table, JSON, or an SVG chart of the interval
// and the parallaxes over the frames (`polyline.blend-start`, `.blend-end`, `.p-start`,
// `.p-end`, `.p-mid`, one each per blend). Each frame's values are resolve_frame_rigs' (its keys
// evaluated, its renders' headers read and checked).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/frame_rigs.h"

namespace multirig {

struct FrameBlendValues {
    double start = 0, end = 0;
    double p_start = 0;  ///< the near rig's parallax at start (pixels)
    double p_end = 0;    ///< the far rig's parallax at end
    double p_mid = 0;    ///< the composite's parallax at (start + end) / 2
};

struct FrameAnalysis {
    FrameRigs rigs;
    std::vector<FrameBlendValues> blends;
};

/// Each frame of `frames` resolved and analysed (Error as resolve_frame_rigs).
std::vector<FrameAnalysis> analyze_frames(const Shot& shot, const std::vector<int>& frames);

std::string frames_analysis_text(const std::vector<FrameAnalysis>& frames);
/// [{"frame", "blends": [{start, end, p_start, p_end, p_mid}], "rigs": FrameRigs::to_json()'s
/// rigs}, ...]
nlohmann::json frames_analysis_json(const std::vector<FrameAnalysis>& frames);
std::string frames_analysis_svg(const std::vector<FrameAnalysis>& frames);

}  // namespace multirig
