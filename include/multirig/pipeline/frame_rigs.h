// One frame's camera and rigs, resolved: what the shot types, else what the frame's renders
// record in their headers (io/header_camera.h, stereo/eye_pair.h), the two checked against each
// other (docs/shot-file.md, "Cameras from the renders").
//
// Every per-frame consumer takes these values (the frame job, its stamp and --stats, the
// outputs' multirig:* attributes, analyze --frame, the report, tune, Python's Shot.at), so that
// a frame whose renders changed camera is composited with its own. FrameRigs is a plain value:
// a later evaluation of keyed (animated) shot values per frame feeds the same type.
//
// Per rig, for frame F:
// - a rig that types no values takes interaxial and HIT from its pair's headers (the HIT 0 when
//   they record a pose but no principal point);
// - a rig that types them is checked: with header_cameras "check" (default) its parallax at each
//   end of its blends must be within kParallaxAgreementPx of the headers', else Error naming the
//   key, both values, the frame and the attribute; with "override" the typed values win and a
//   disagreement is one warning;
// - the camera's focal length, cx and cy, where the shot's "camera" lacks them, come from rig 0's
//   pair (cx, cy the centre when its headers give no principal point); a typed focal length is
//   checked against the headers alike.
// Every rig's focal length must be the camera's, its pair's principal point the camera's, its
// viewing direction and centre rig 0's (design.md 2: one camera, one rig centre).
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/io/header_camera.h"
#include "multirig/pipeline/shot.h"
#include "multirig/stereo/camera.h"

namespace multirig {

/// How far (pixels) a typed rig's parallax may be from its renders' at the ends of its blends.
inline constexpr double kParallaxAgreementPx = 0.05;

struct FrameRigs {
    int frame = 0;
    Camera camera;
    std::vector<Rig> rigs;  ///< near to far, as the shot lists them
    /// The blends at this frame (their keys evaluated, shot_keys.h).
    std::vector<BlendSettings> blends;
    /// Where each value came from: "shot" or "<attribute> of <files>".
    std::string camera_source;
    std::vector<std::string> rig_sources;
    std::vector<std::string> warnings;  ///< header_cameras "override" disagreements

    /// {"frame", "camera": {width, height, focal_px, cx, cy, source},
    ///  "rigs": [{name, interaxial, hit_px, convergence, source}], "blends": [{...}, ...]}
    nlohmann::json to_json() const;
};

/// The header cameras of the first pass of every rig eye: [rig][eye_index].
using RenderCameras = std::vector<std::array<HeaderCamera, 2>>;

/// Opens the first pass of every rig eye of `shot` at `frame` and reads its camera (headers
/// only). Error names the render.
RenderCameras read_render_cameras(const Shot& shot, int frame);

/// The frame's values from `shot` and `cameras` (see the banner). Error "<file>: rigs[k]...".
FrameRigs resolve_frame_rigs(const Shot& shot, int frame, const RenderCameras& cameras);
/// read_render_cameras, then resolve_frame_rigs.
FrameRigs resolve_frame_rigs(const Shot& shot, int frame);

/// `shot` with the frame's camera, rigs and blends (its typed values, flags and keys kept, so
/// that another frame can be resolved from it).
Shot shot_at_frame(const Shot& shot, const FrameRigs& rigs);

/// Every frame of `frames` resolved (its keys evaluated, its renders' headers read and checked)
/// and its blends validated, before any frame is composited: the first failing frame is an Error
/// naming it ("shot.json: blends[0]: frame 1042: start (61.2) must be less than end (60)").
/// Returns the warnings (each distinct one once): header_cameras "override" disagreements and,
/// with allow_inconsistent, inconsistent blends.
std::vector<std::string> validate_shot_frames(const Shot& shot, const std::vector<int>& frames,
                                              bool allow_inconsistent);

}  // namespace multirig
