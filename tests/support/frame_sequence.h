// A small shot of several frames for the farm and report tests: the castle rendered once per
// frame with a different jitter seed (so that frames differ), linked as fg.left.0001.exr ...
// under <dir>/renders, and a shot file <dir>/shot.json whose inputs and outputs use ####.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace multirig::test {

struct FrameSequence {
    std::filesystem::path dir;   ///< the shot's folder
    std::filesystem::path shot;  ///< <dir>/shot.json
    int first = 1, last = 6;
    std::string frames() const { return std::to_string(first) + "-" + std::to_string(last); }
    /// Every output of `frame` (flat left/right EXR, side-by-side and anaglyph PNG).
    std::vector<std::filesystem::path> outputs(int frame) const;
};

/// Renders frames first..last at 64x28 (1 spp) into `dir` and writes the shot. Fails the test
/// (ADD_FAILURE) when a render fails.
FrameSequence make_frame_sequence(const std::filesystem::path& dir, int first = 1, int last = 6);

/// The bytes of a file ("" when it cannot be read).
std::string file_bytes(const std::filesystem::path& path);

/// How often `needle` occurs in `text` (e.g. the rows or points of a class in a report's page).
size_t count_of(const std::string& text, const std::string& needle);

}  // namespace multirig::test
