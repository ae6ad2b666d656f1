// The built-in demo scenes (design.md 6), usable without the scenes/ folder: their scene and
// rigs JSON texts are embedded in the library (byte-identical to scenes/<name>.json and
// scenes/<name>.rigs.json; a test checks it). Documented in docs/scenes.md.
//
// All four use the same rigs (camera 2048x858, f = 1800 px): "fg" (b = 0.2, convergence 10)
// and "bg" (b = 1.0, convergence 30), near to far, and the same suggested blend interval
// [20, 60): p_fg(20) = 18 px < p_bg(60) = 30 px, so it is disparity-consistent (design.md 2).
// - castle: semi-transparent sack (z 7.5) and tree (z 11-13) in front, checker ground through all
//   depths, a rock (z 30) and a post (z 42) in the blend, house and castle behind (z 62-84).
// - lines:  ground (y = -3) textured with line segments along and across z, through the blend;
//   a striped backdrop at z = 130 (paper Figure 6).
// - fog:    a dense fog bank (volume, z 16-64, straddling both blend ends) with a
//   semi-transparent sphere and a block inside it, a ball in front and a wall behind.
// - smoke:  dense volumes in the blend (issue 10's benchmark case): 19 overlapping smoke slabs
//   (z 10-61.25, staggered by 2.5, each 6.25 deep: a cut every 1.25) and a semi-transparent sphere
//   (z 19-61) crossing the whole blend; ~21 volume samples per pixel inside [20, 60) at 2048x858.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "multirig/blend/blend_settings.h"
#include "multirig/stereo/rig_config.h"
#include "multirig/render/scene.h"

namespace multirig {

struct BuiltinScene {
    std::string_view name;
    std::string_view scene_json;  ///< text of scenes/<name>.json
    std::string_view rigs_json;   ///< text of scenes/<name>.rigs.json
    double blend_za;              ///< suggested blend interval [za, zb) between the two rigs
    double blend_zb;
};

/// The suggested blend interval of every built-in scene.
inline constexpr double kBuiltinBlendZa = 20.0;
inline constexpr double kBuiltinBlendZb = 60.0;

std::span<const BuiltinScene> builtin_scenes();
/// Their names for messages and help texts: "castle, lines, fog, smoke".
std::string builtin_scene_list();
/// nullptr when `name` is not a built-in scene.
const BuiltinScene* find_builtin_scene(std::string_view name);
/// Parsed scene and rigs of a built-in (throws Error for an unknown name).
Scene builtin_scene(std::string_view name);
/// The rigs as scenes/<name>.rigs.json gives them: no clipping planes.
RigSet builtin_rigs(std::string_view name);
/// The blend of the scene's own shot: [blend_za, blend_zb) with the defaults of BlendSettings.
BlendSettings builtin_blend(std::string_view name);
/// builtin_rigs with the clipping planes of the scene's own shot (clip_planes_of_blends of
/// builtin_blend: fg [0, zb), bg [za, inf)): what `multirig render --scene NAME` renders.
RigSet builtin_clipped_rigs(std::string_view name);

}  // namespace multirig
