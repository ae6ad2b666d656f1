// The built-in animated shot: a camera move through a built-in scene and the keyed shot that
// follows it (docs/scenes.md, "The castle move"). `multirig render --scene castle --frames 1-48
// -o DIR` renders it; `multirig demo --frames` composites it and measures it against the truth.
//
// The move is a dolly: the rig centre travels along +z (a KeyCurve of frames), toward the
// castle. The shot is the depth script that follows it: each rig's interaxial and convergence
// and the blend interval keyed over the frames (shot_keys.h), so that the blend keeps the same
// part of the scene (the rock, the post) as it comes nearer. Each frame renders the scene moved
// into the camera's space (render/scene.h, translated), each rig clipped by that frame's blend,
// and records the frame's pose in its headers (worldToCamera, io/header_camera.h): the shot's
// typed keys are checked against them frame by frame when it is composited.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "multirig/base/key_curve.h"
#include "multirig/render/render_job.h"
#include "multirig/render/scene.h"
#include "multirig/stereo/camera.h"

namespace multirig {

struct CameraMove {
    std::string scene;            ///< the built-in scene it moves through
    int first_frame = 1, last_frame = 48;
    KeyCurve dolly{{Key{}}, KeyInterp::Linear};  ///< the rig centre's z (scene units) per frame
    /// The keyed shot (docs/shot-file.md) without "camera": names relative to its folder,
    /// renders <rig>.<eye>.####.exr, outputs out/move.<eye>.####.exr and previews.
    nlohmann::json shot;
};

/// The move of built-in `scene`, or nullptr (castle has one).
const CameraMove* find_camera_move(std::string_view scene);

/// The move's shot file name inside DIR: "<scene>-move.shot.json".
std::string camera_move_shot_name(const CameraMove& move);

/// The move's shot with `camera` (the built-in rigs' camera, scaled to the render's size).
nlohmann::json camera_move_shot(const CameraMove& move, const Camera& camera);

/// The scene as frame `frame`'s camera sees it (moved by minus the dolly).
Scene camera_move_scene(const CameraMove& move, const Scene& scene, int frame);

/// Writes DIR/camera_move_shot_name (the keyed shot at `camera`) and renders `frames` of the
/// move into DIR, frame by frame, every frame's values validated first (Error "<shot>:
/// blends[0]: frame N: ..."; nothing is written then). Returns the shot file's path.
std::string render_camera_move(const CameraMove& move, const Scene& scene, const Camera& camera,
                               const std::vector<int>& frames, const std::filesystem::path& dir,
                               DeepRenderFilesOptions options);

}  // namespace multirig
