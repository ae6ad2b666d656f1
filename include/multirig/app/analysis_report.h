// What `multirig analyze` reports about a shot's blends: the composite's parallax p_c(z) beside
// the rigs' p_m, p_{m+1}, whether it is monotone (and where not), the slope jumps at the interval
// ends (C1 or not), as a table, JSON, and an SVG with the parallax plot and a top view of a few
// cast rays in a slice (paper Figure 5).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/blend/blend_analysis.h"

namespace multirig {

// ShotAnalysis and analyze_shot: blend/blend_analysis.h.

/// A table of p_near, p_far, p_c at `rows` depths per blend, plus the verdicts.
std::string analysis_text(const ShotAnalysis& a, int rows = 9);
nlohmann::json analysis_json(const ShotAnalysis& a);
/// Self-contained SVG: per blend a parallax plot, and a top view (X right, z up the page) of
/// cast rays of both eyes at a few columns across the frame.
std::string analysis_svg(const ShotAnalysis& a);

}  // namespace multirig
