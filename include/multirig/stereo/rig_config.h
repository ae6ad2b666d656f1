// Reading cameras and rigs from JSON (rigs files and shot files share these).
//
// Camera: {"width", "height", and one of "focal_px" | "hfov_deg" | "focal_mm" + "aperture_mm",
//          optional "cx", "cy" (pixels; default W/2, H/2)}.
// Rig:    {"name", "interaxial" (> 0, scene units), and one of "convergence" (> 0, scene units,
//          h = f*b/zc) | "hit_px" (pixels)}; in a rigs file also optional "near" and "far", the
//          rig's clipping planes (planar z, 0 <= near < far; far omitted: infinity).
// Errors name the JSON path, e.g. "rigs[1].interaxial: must be > 0", prefixed by the file.
#pragma once

#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "multirig/base/json.h"
#include "multirig/stereo/camera.h"

namespace multirig {

/// The longest focal length a camera may have (pixels): a 1-degree lens on a 65536-pixel image
/// is 3.8e6 px.
inline constexpr double kFocalPxMax = 1e7;

/// `where` is the JSON path of `j` including the file, e.g. "shot.json: camera". The focal length
/// is at most kFocalPxMax and cx, cy within one image size of the image ([-W, 2W], [-H, 2H]).
Camera parse_camera(const nlohmann::json& j, const std::string& where);
Rig parse_rig(const nlohmann::json& j, const Camera& camera, const std::string& where);

/// The most rigs a shot or rigs file may list (real shots have two to five).
inline constexpr size_t kRigsMax = 64;

/// A rigs file: {"camera": {...}, "rigs": [{...}, ...]} (at most kRigsMax rigs).
struct RigSet {
    Camera camera;
    std::vector<Rig> rigs;
    /// clips[k]: rig k's clipping planes (what the renderer renders of the scene); empty or
    /// shorter than rigs: the rigs without an entry clip nothing.
    std::vector<ClipPlanes> clips;

    ClipPlanes clip(size_t k) const { return k < clips.size() ? clips[k] : ClipPlanes{}; }
};
/// A rig's optional "near" and "far" (`where` is the rig's JSON path): Error unless
/// 0 <= near < far (both finite; far may be omitted).
ClipPlanes parse_clip_planes(const nlohmann::json& j, const std::string& where);
RigSet parse_rig_set(const nlohmann::json& j, const std::string& where);
RigSet load_rig_set(const std::string& path);

}  // namespace multirig
