// Fuzzes the shot parser (pipeline/shot.h) from JSON text, through load_shot as `multirig
// composite SHOT.json` calls it, then as the frame job does: a second parse with a camera taken
// from the renders' headers, and the expansion of every file name for a few frames.
#include <climits>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/shot.h"

namespace {
using namespace multirig;

void expand_names(const Shot& shot) {
    for (int frame : {0, 1001, -7, INT_MIN, INT_MAX}) {
        for (const auto& rig : shot.rigs)
            for (const auto& eye : rig.eyes)
                for (const auto& pass : eye.passes) (void)expand_frame(pass, frame);
        for (const auto* name :
             {&shot.output.left, &shot.output.right, &shot.output.stereo, &shot.output.preview})
            (void)expand_frame(*name, frame);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string& file = fuzz::write_input("shot.json", data, size);
    fuzz::refuses_or_runs([&] {
        Shot shot = load_shot(file);
        (void)shot.has_frame_patterns();
        expand_names(shot);
        Camera header;
        header.width = 64;
        header.height = 36;
        header.focal_px = 50;
        header.cx = 32;
        header.cy = 18;
        (void)load_shot(file, header);
    });
    return 0;
}
