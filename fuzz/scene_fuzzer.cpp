// Fuzzes the scene parser (render/scene_file.h) from JSON text, then casts a few rays into a
// scene it accepts (trace_path, as `multirig render` and the curved-ray truth do), so that values
// the parser lets through are also values the renderer survives.
#include <Imath/ImathVec.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_input.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/render/scene_file.h"

namespace {
using namespace multirig;

void cast_rays(const Scene& scene) {
    const Imath::V3d from(0, 0, 0);
    for (const Imath::V3d& to :
         {Imath::V3d(0, 0, 1), Imath::V3d(0.3, -0.2, 1), Imath::V3d(-1, 1, 1)}) {
        const std::vector<Imath::V3d> ray{from, to};
        (void)composite(trace_path(scene, ray, true));
    }
    // A bent path, as a curved ray through a blend interval is.
    const std::vector<Imath::V3d> bent{{0, 0, 0}, {0.1, 0, 5}, {0.5, 0.1, 20}, {0.6, 0.1, 60}};
    (void)trace_path(scene, bent, true);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    fuzz::refuses_or_runs([&] {
        Scene scene = parse_scene_text(fuzz::as_text(data, size), "scene.json:");
        cast_rays(scene);
    });
    return 0;
}
