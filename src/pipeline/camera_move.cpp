#include "multirig/pipeline/camera_move.h"

#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/shot_render.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The castle move: the rigs of the demo (fg 0.1 / 18, bg 1.0 / 45, blend [20, 60)) at frame 1,
// dollying 4 units toward the castle by frame 48, slowly at first. The convergences and the
// blend ends keep their distance to the moving camera (each is its frame-1 value minus the
// dolly, keyed at the dolly's own keys with the same monotone cubic, so they follow it
// exactly); the interaxials shrink linearly, fg most, as the sack (z 7.5) comes near.
const char* const kCastleMoveShot = R"json({
  "rigs": [
    {"name": "fg",
     "interaxial": {"keys": [[1, 0.1], [48, 0.04]], "interp": "linear"},
     "convergence": {"keys": [[1, 18], [24, 16.5], [48, 14]], "interp": "smooth"},
     "left": "fg.left.####.exr", "right": "fg.right.####.exr"},
    {"name": "bg",
     "interaxial": {"keys": [[1, 1.0], [48, 0.85]], "interp": "linear"},
     "convergence": {"keys": [[1, 45], [24, 43.5], [48, 41]], "interp": "smooth"},
     "left": "bg.left.####.exr", "right": "bg.right.####.exr"}
  ],
  "blends": [
    {"start": {"keys": [[1, 20], [24, 18.5], [48, 16]], "interp": "smooth"},
     "end": {"keys": [[1, 60], [24, 58.5], [48, 56]], "interp": "smooth"}}
  ],
  "output": {"left": "out/move.left.####.exr", "right": "out/move.right.####.exr",
             "preview": "out/move.####", "floating_window": "auto"}
})json";

CameraMove castle_move() {
    CameraMove m;
    m.scene = "castle";
    m.first_frame = 1;
    m.last_frame = 48;
    m.dolly = KeyCurve({{1, 0.0}, {24, 1.5}, {48, 4.0}}, KeyInterp::Smooth);
    m.shot = json::parse(kCastleMoveShot);
    return m;
}

// Every frame's values checked on the camera before anything is written: the renders are made
// from them, so there are no headers to check yet.
void validate_move_frames(const Shot& shot, const std::vector<int>& frames) {
    for (int frame : frames) {
        const Shot at = shot_values_at(shot, frame);
        try {
            validate_blends(*shot.camera, at.rig_list(), at.blends, false, shot.file + ":");
        } catch (const Error& e) {
            rethrow_at_frame(e, frame);
        }
    }
}

}  // namespace

const CameraMove* find_camera_move(std::string_view scene) {
    static const CameraMove castle = castle_move();
    return scene == castle.scene ? &castle : nullptr;
}

std::string camera_move_shot_name(const CameraMove& move) { return move.scene + "-move.shot.json"; }

json camera_move_shot(const CameraMove& move, const Camera& camera) {
    json shot = move.shot;
    shot["camera"] = {{"width", camera.width}, {"height", camera.height},
                      {"focal_px", camera.focal_px}};
    return shot;
}

Scene camera_move_scene(const CameraMove& move, const Scene& scene, int frame) {
    return translated(scene, {0, 0, -move.dolly.at(frame)});
}

std::string render_camera_move(const CameraMove& move, const Scene& scene, const Camera& camera,
                               const std::vector<int>& frames, const fs::path& dir,
                               DeepRenderFilesOptions options) {
    const std::string file = (dir / camera_move_shot_name(move)).string();
    const json text = camera_move_shot(move, camera);
    const Shot shot = parse_shot(text, file);
    validate_move_frames(shot, frames);
    const std::vector<ShotRenders> renders = shot_render_targets(shot, frames);
    make_output_folder(dir, file);
    write_text_file(file, text.dump(2) + "\n");
    for (const ShotRenders& r : renders) {
        options.rig_centre = {0, 0, move.dolly.at(r.frame)};
        render_deep_targets(camera_move_scene(move, scene, r.frame), r.rigs, r.targets, options);
    }
    return file;
}

}  // namespace multirig
