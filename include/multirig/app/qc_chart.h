// The stereo QC's pictures for the shot report (docs/qc.md, "The chart"): inline SVG, no script.
//
// - The depth chart: one point per frame (`<g class='qc-frame' data-frame='N'>`): a bar from the
//   frame's 0.1 to its 99.9 percentile and a thin line between its extremes, in % of the width,
//   negative (in front of the screen) at the bottom; the limits as a green band
//   (`rect.qc-limits`), the excursion band as a paler one (`rect.qc-excursions`), the screen
//   plane as a line; frames outside their limits drawn red, frames with a side-edge window
//   violation ringed (`circle.qc-violation`).
// - A frame's histogram thumbnail (`svg.qc-histogram`): its 0.1 % bins as bars, the limits as
//   lines (`line.qc-limit`).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "multirig/pipeline/stereo_qc.h"

namespace multirig {

/// `frames`: (frame number, its QC) in frame order; `limits`: the shot's.
std::string qc_depth_chart_svg(const std::vector<std::pair<int, FrameQc>>& frames,
                               const QcLimits& limits);
std::string qc_histogram_svg(const FrameQc& qc);

}  // namespace multirig
