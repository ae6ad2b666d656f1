#include "support/frame_sequence.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "support/test_support.h"

namespace multirig::test {
namespace fs = std::filesystem;

namespace {
std::string frame_name(int frame) {
    std::string d = std::to_string(frame);
    return std::string(d.size() < 4 ? 4 - d.size() : 0, '0') + d;
}
}  // namespace

std::vector<fs::path> FrameSequence::outputs(int frame) const {
    const std::string f = frame_name(frame);
    return {dir / "comp" / ("left." + f + ".exr"), dir / "comp" / ("right." + f + ".exr"),
            dir / "comp" / ("preview." + f + ".sbs.png"),
            dir / "comp" / ("preview." + f + ".anaglyph.png")};
}

FrameSequence make_frame_sequence(const fs::path& dir, int first, int last) {
    FrameSequence s;
    s.dir = dir;
    s.shot = dir / "shot.json";
    s.first = first;
    s.last = last;
    fs::create_directories(dir / "renders");
    for (int f = first; f <= last; ++f) {
        const fs::path r = dir / "frames" / std::to_string(f);
        auto run = run_cli("render --scene castle --size 64x28 --spp 1 --threads 1 --seed " +
                           std::to_string(f) + " -o " + r.string());
        if (run.exit_code != 0) ADD_FAILURE() << run.err;
        for (const char* n : {"fg.left", "fg.right", "bg.left", "bg.right"})
            fs::create_symlink(r / (std::string(n) + ".exr"),
                               dir / "renders" / (std::string(n) + "." + frame_name(f) + ".exr"));
    }
    std::ofstream(s.shot) << R"({
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10.0,
     "left": "renders/fg.left.####.exr", "right": "renders/fg.right.####.exr"},
    {"name": "bg", "interaxial": 1.0, "convergence": 30.0,
     "left": "renders/bg.left.####.exr", "right": "renders/bg.right.####.exr"}],
  "blends": [{"start": 20.0, "end": 60.0}],
  "output": {"left": "comp/left.####.exr", "right": "comp/right.####.exr",
             "preview": "comp/preview.####"}
}
)";
    return s;
}

std::string file_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

size_t count_of(const std::string& text, const std::string& needle) {
    size_t n = 0;
    for (size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
    return n;
}

}  // namespace multirig::test
