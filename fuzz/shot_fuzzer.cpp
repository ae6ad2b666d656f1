// Fuzzes the shot parser (pipeline/shot.h) from JSON text, through load_shot as `multirig
// composite SHOT.json` calls it; then, for a shot complete with its camera, the checks of the whole
// shot (validate_shot, as the compositor runs them), and the expansion of every file name for a
// few frames. (A shot without a camera would take it from a render's header: files the harness
// does not have.)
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
        if (shot.camera) (void)validate_shot(shot, true);
    });
    return 0;
}
