// The castle move against its curved-ray truth, frame by frame (docs/quality.md, "The castle
// move"): each frame's composite, with its keyed rigs and blend and the dollied scene, against
// render_curved of the same frame, at the conditions of the still castle's figure (384x161, 4
// rays per pixel, seed 1, clipped renders, the defaults). Each frame must stay within the still
// castle's bound (0.002, ground_truth_test): a keyed frame is no worse than a still one.
#include <gtest/gtest.h>

#include <cstdio>

#include "multirig/pipeline/camera_move.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/curved_truth.h"
#include "multirig/render/deep_renderer.h"
#include "support/test_support.h"

namespace multirig {

TEST(CameraMoveTruth, EveryFrameIsWithinTheStillCastlesBound) {
    constexpr double kStillCastleBound = 0.002;
    test::TempDir dir;
    const CameraMove& move = *find_camera_move("castle");
    const Scene scene = builtin_scene("castle");
    const Camera cam = scale_rig_set(builtin_rigs("castle"), 384, 161).camera;
    const std::vector<int> frames = {1, 13, 25, 37, 48};
    DeepRenderFilesOptions o;
    o.scene_label = "castle";
    o.render.spp = 4;
    o.render.seed = 1;
    const std::string file = render_camera_move(move, scene, cam, frames, dir.path(), o);
    nlohmann::json shot_json = load_json_file(file);
    shot_json["output"].erase("floating_window");  // the truth has no window masks
    const Shot shot = parse_shot(shot_json, file);
    CurvedRenderOptions co;
    co.spp = 4;
    co.seed = 1;
    std::printf("frame  dolly  blend            mean abs RGBA left  right\n");
    for (int f : frames) {
        FrameJobOptions jo;
        const FrameImages comp = composite_frame(shot, f, jo);
        const FrameRigs fr = resolve_frame_rigs(shot, f);
        double err[2];
        for (int e = 0; e < 2; ++e) {
            const FlatImage truth =
                render_curved(camera_move_scene(move, scene, f), fr.camera, fr.rigs, fr.blends,
                              eye_at(e), {0, 0, cam.width, cam.height}, co);
            err[e] = compare_rgba(truth, comp.eyes[size_t(e)]).mean_abs_rgba;
            EXPECT_LE(err[e], kStillCastleBound) << "frame " << f << " eye " << e;
        }
        std::printf("%5d  %5.2f  [%6.2f, %6.2f)  %.5f  %.5f\n", f, move.dolly.at(f),
                    fr.blends[0].start, fr.blends[0].end, err[0], err[1]);
    }
}

}  // namespace multirig
