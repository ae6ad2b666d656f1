// Frame-numbered file names, as render farms write them.
//
// A pattern holds one run of '#' (one digit each, zero-padded: "fg.####.exr" -> "fg.1001.exr") or a
// printf-style "%0Nd" / "%d". A name without either is the same file for every frame.
//
// `literal`: the length of a leading part that is never searched for the token. A shot's names
// are joined to its folder, which is where the shot lies, not part of its pattern: a shot in
// "/tmp/take#2/" that names "fg.exr" reads "/tmp/take#2/fg.exr" at every frame
// (Shot::literal_length gives the length for a shot's names).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace multirig {

/// The widest zero padding a pattern may ask for: an int frame has at most 10 digits, so a wider
/// one is a typo, and a huge one ("%0999999999d") would build a gigabyte name.
constexpr int kMaxFramePadding = 16;

bool has_frame_pattern(const std::string& pattern, size_t literal = 0);
/// The file name of `frame`; negative frames keep their sign ("-001"). Error(pattern, ...) when
/// the pattern pads to more than kMaxFramePadding digits.
std::string expand_frame(const std::string& pattern, int frame, size_t literal = 0);

/// A pattern with its frame token split out: a frame's name is prefix, the frame zero-padded to
/// `width` digits (0: not padded), suffix.
struct FramePattern {
    std::string prefix, suffix;
    int width = 0;
};
/// The parts of `pattern`; nullopt when it has no frame token. Error as expand_frame.
std::optional<FramePattern> split_frame_pattern(const std::string& pattern, size_t literal = 0);
std::string expand_frame(const FramePattern& pattern, int frame);
/// The frame whose file name under `pattern` is `name`, if there is one.
std::optional<int> frame_of_name(const FramePattern& pattern, const std::string& name);

/// The most frames a range may hold.
constexpr long long kMaxFrames = 1000000;

/// Frames "A-B" (inclusive, A <= B), "A", or "A-BxS" (step S), each an int, at most kMaxFrames
/// of them; Error(where, ...) otherwise.
std::vector<int> parse_frame_range(const std::string& text, const std::string& where);

}  // namespace multirig
