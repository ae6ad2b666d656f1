// Fuzzes the frame range parser and the frame-pattern expansion (pipeline/frame_pattern.h):
// the input's first line is a `--frames` value, the rest a file name from a shot.
#include <climits>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_input.h"
#include "multirig/pipeline/frame_pattern.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace multirig;
    const std::string text(fuzz::as_text(data, size));
    const size_t newline = text.find('\n');
    const std::string range = text.substr(0, newline);
    const std::string pattern = newline == std::string::npos ? "" : text.substr(newline + 1);
    std::vector<int> frames = {0, 1, -1, INT_MIN, INT_MAX};
    fuzz::refuses_or_runs([&] {
        std::vector<int> parsed = parse_frame_range(range, "--frames");
        if (parsed.empty()) {  // a range always holds its first frame
            std::fprintf(stderr, "FINDING: parse_frame_range accepted an empty range\n");
            std::abort();
        }
        frames.push_back(parsed.front());
        frames.push_back(parsed.back());
    });
    fuzz::refuses_or_runs([&] {
        (void)has_frame_pattern(pattern);
        for (int frame : frames) (void)expand_frame(pattern, frame);
    });
    return 0;
}
