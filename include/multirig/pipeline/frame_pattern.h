// Frame-numbered file names, as render farms write them.
//
// A pattern holds one run of '#' (one digit each, zero-padded: "fg.####.exr" -> "fg.1001.exr") or a
// printf-style "%0Nd" / "%d". A name without either is the same file for every frame.
#pragma once

#include <string>
#include <vector>

namespace multirig {

bool has_frame_pattern(const std::string& pattern);
/// The file name of `frame`; negative frames keep their sign ("-001").
std::string expand_frame(const std::string& pattern, int frame);

/// Frames "A-B" (inclusive, A <= B), "A", or "A-BxS" (step S); Error(where, ...) otherwise.
std::vector<int> parse_frame_range(const std::string& text, const std::string& where);

}  // namespace multirig
