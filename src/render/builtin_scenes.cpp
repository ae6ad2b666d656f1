// Generated from scenes/*.json (kept byte-identical; builtin scenes test checks it).
#include "multirig/render/builtin_scenes.h"

#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/render/scene_file.h"

namespace multirig {
namespace {
constexpr std::string_view k_castle_scene = R"json({
  "name": "castle",
  "objects": [
    {"type": "plane", "name": "ground", "point": [0, -1.5, 0], "normal": [0, 1, 0],
     "texture": {"type": "checker", "colors": [[0.22, 0.35, 0.12], [0.32, 0.46, 0.17]], "size": 2}},
    {"type": "sphere", "name": "sack", "center": [1.6, -0.9, 7.5], "radius": 0.6,
     "color": [0.62, 0.46, 0.26], "opacity": 0.5},
    {"type": "box", "name": "trunk", "min": [-3.3, -1.5, 11.7], "max": [-2.8, 0.8, 12.2],
     "color": [0.30, 0.18, 0.08]},
    {"type": "sphere", "name": "foliage", "center": [-3.05, 1.6, 12.0], "radius": 1.3,
     "color": [0.10, 0.40, 0.10], "opacity": 0.6},
    {"type": "sphere", "name": "foliage2", "center": [-2.2, 1.0, 11.2], "radius": 0.8,
     "color": [0.15, 0.50, 0.12], "opacity": 0.5},
    {"type": "sphere", "name": "rock", "center": [4.0, -1.2, 30.0], "radius": 0.8,
     "color": [0.45, 0.45, 0.42]},
    {"type": "box", "name": "post", "min": [-6.0, -1.5, 42.0], "max": [-5.6, 2.0, 42.4],
     "color": [0.40, 0.28, 0.16]},
    {"type": "box", "name": "house", "min": [-30, -1.5, 62], "max": [-24, 3.5, 67],
     "color": [0.70, 0.60, 0.45]},
    {"type": "box", "name": "gate", "min": [-2, -1.5, 67.6], "max": [2, 3.5, 68.01],
     "color": [0.15, 0.10, 0.08]},
    {"type": "box", "name": "wall", "min": [-14, -1.5, 68], "max": [14, 7, 70],
     "color": [0.55, 0.52, 0.48]},
    {"type": "box", "name": "tower_left", "min": [-18, -1.5, 66], "max": [-13, 12, 71],
     "color": [0.50, 0.47, 0.44]},
    {"type": "box", "name": "tower_right", "min": [13, -1.5, 66], "max": [18, 12, 71],
     "color": [0.50, 0.47, 0.44]},
    {"type": "box", "name": "keep", "min": [-5, -1.5, 76], "max": [5, 16, 84],
     "color": [0.60, 0.56, 0.50]}
  ]
}
)json";

constexpr std::string_view k_castle_rigs = R"json({
  "camera": {"width": 2048, "height": 858, "focal_px": 1800},
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10},
    {"name": "bg", "interaxial": 1.0, "convergence": 30}
  ]
}
)json";

constexpr std::string_view k_lines_scene = R"json({
  "name": "lines",
  "objects": [
    {"type": "plane", "name": "ground", "point": [0, -3, 0], "normal": [0, 1, 0],
     "texture": {"type": "lines", "color": [0.80, 0.80, 0.78], "line_color": [0.05, 0.05, 0.08],
                 "width": 0.08, "segments": [
        [-6, 5, -6, 120],
        [-4.5, 5, -4.5, 120],
        [-3, 5, -3, 120],
        [-1.5, 5, -1.5, 120],
        [0, 5, 0, 120],
        [1.5, 5, 1.5, 120],
        [3, 5, 3, 120],
        [4.5, 5, 4.5, 120],
        [6, 5, 6, 120],
        [-8, 10, 8, 10],
        [-8, 15, 8, 15],
        [-8, 20, 8, 20],
        [-8, 25, 8, 25],
        [-8, 30, 8, 30],
        [-8, 35, 8, 35],
        [-8, 40, 8, 40],
        [-8, 45, 8, 45],
        [-8, 50, 8, 50],
        [-8, 55, 8, 55],
        [-8, 60, 8, 60],
        [-8, 65, 8, 65],
        [-8, 70, 8, 70],
        [-8, 75, 8, 75],
        [-8, 80, 8, 80],
        [-8, 85, 8, 85],
        [-8, 90, 8, 90],
        [-8, 95, 8, 95],
        [-8, 100, 8, 100]
     ]}},
    {"type": "plane", "name": "backdrop", "point": [0, 0, 130], "normal": [0, 0, -1],
     "texture": {"type": "stripes", "colors": [[0.35, 0.45, 0.60], [0.45, 0.55, 0.70]],
                 "size": 4}}
  ]
}
)json";

constexpr std::string_view k_lines_rigs = R"json({
  "camera": {"width": 2048, "height": 858, "focal_px": 1800},
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10},
    {"name": "bg", "interaxial": 1.0, "convergence": 30}
  ]
}
)json";

constexpr std::string_view k_fog_scene = R"json({
  "name": "fog",
  "objects": [
    {"type": "plane", "name": "ground", "point": [0, -1.5, 0], "normal": [0, 1, 0],
     "texture": {"type": "checker", "colors": [[0.22, 0.35, 0.12], [0.32, 0.46, 0.17]], "size": 2}},
    {"type": "sphere", "name": "ball", "center": [-1.5, -0.5, 10], "radius": 1.0,
     "color": [0.70, 0.20, 0.15]},
    {"type": "volume", "name": "fog", "min": [-60, -1.5, 16], "max": [60, 8, 64],
     "density": 0.04, "color": [0.75, 0.78, 0.82]},
    {"type": "sphere", "name": "glass", "center": [2.0, 0.5, 40], "radius": 1.5,
     "color": [0.20, 0.40, 0.80], "opacity": 0.5},
    {"type": "box", "name": "block", "min": [-8, -1.5, 30], "max": [-5, 3, 33],
     "color": [0.45, 0.40, 0.35]},
    {"type": "box", "name": "wall", "min": [-20, -1.5, 75], "max": [20, 9, 77],
     "color": [0.55, 0.52, 0.48]}
  ]
}
)json";

constexpr std::string_view k_fog_rigs = R"json({
  "camera": {"width": 2048, "height": 858, "focal_px": 1800},
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10},
    {"name": "bg", "interaxial": 1.0, "convergence": 30}
  ]
}
)json";

constexpr std::string_view k_smoke_scene = R"json({
  "name": "smoke",
  "objects": [
    {"type": "plane", "name": "ground", "point": [0, -3, 0], "normal": [0, 1, 0],
     "texture": {"type": "checker", "colors": [[0.22, 0.35, 0.12], [0.32, 0.46, 0.17]], "size": 2}},
    {"type": "volume", "name": "smoke1", "z0": 10, "z1": 16.25, "density": 0.008,
     "color": [0.86, 0.80, 0.72]},
    {"type": "volume", "name": "smoke2", "z0": 12.5, "z1": 18.75, "density": 0.008,
     "color": [0.70, 0.74, 0.84]},
    {"type": "volume", "name": "smoke3", "z0": 15, "z1": 21.25, "density": 0.008,
     "color": [0.80, 0.80, 0.80]},
    {"type": "volume", "name": "smoke4", "z0": 17.5, "z1": 23.75, "density": 0.008,
     "color": [0.76, 0.70, 0.66]},
    {"type": "volume", "name": "smoke5", "z0": 20, "z1": 26.25, "density": 0.008,
     "color": [0.68, 0.78, 0.80]},
    {"type": "volume", "name": "smoke6", "z0": 22.5, "z1": 28.75, "density": 0.008,
     "color": [0.86, 0.80, 0.72]},
    {"type": "volume", "name": "smoke7", "z0": 25, "z1": 31.25, "density": 0.008,
     "color": [0.70, 0.74, 0.84]},
    {"type": "volume", "name": "smoke8", "z0": 27.5, "z1": 33.75, "density": 0.008,
     "color": [0.80, 0.80, 0.80]},
    {"type": "volume", "name": "smoke9", "z0": 30, "z1": 36.25, "density": 0.008,
     "color": [0.76, 0.70, 0.66]},
    {"type": "volume", "name": "smoke10", "z0": 32.5, "z1": 38.75, "density": 0.008,
     "color": [0.68, 0.78, 0.80]},
    {"type": "volume", "name": "smoke11", "z0": 35, "z1": 41.25, "density": 0.008,
     "color": [0.86, 0.80, 0.72]},
    {"type": "volume", "name": "smoke12", "z0": 37.5, "z1": 43.75, "density": 0.008,
     "color": [0.70, 0.74, 0.84]},
    {"type": "volume", "name": "smoke13", "z0": 40, "z1": 46.25, "density": 0.008,
     "color": [0.80, 0.80, 0.80]},
    {"type": "volume", "name": "smoke14", "z0": 42.5, "z1": 48.75, "density": 0.008,
     "color": [0.76, 0.70, 0.66]},
    {"type": "volume", "name": "smoke15", "z0": 45, "z1": 51.25, "density": 0.008,
     "color": [0.68, 0.78, 0.80]},
    {"type": "volume", "name": "smoke16", "z0": 47.5, "z1": 53.75, "density": 0.008,
     "color": [0.86, 0.80, 0.72]},
    {"type": "volume", "name": "smoke17", "z0": 50, "z1": 56.25, "density": 0.008,
     "color": [0.70, 0.74, 0.84]},
    {"type": "volume", "name": "smoke18", "z0": 52.5, "z1": 58.75, "density": 0.008,
     "color": [0.80, 0.80, 0.80]},
    {"type": "volume", "name": "smoke19", "z0": 55, "z1": 61.25, "density": 0.008,
     "color": [0.76, 0.70, 0.66]},
    {"type": "sphere", "name": "bubble", "center": [6, 4, 40], "radius": 21,
     "color": [0.25, 0.45, 0.90], "opacity": 0.35},
    {"type": "box", "name": "pillar_left", "min": [-9, -3, 30], "max": [-8, 6, 31],
     "color": [0.45, 0.28, 0.16]},
    {"type": "box", "name": "pillar_right", "min": [10, -3, 48], "max": [11.5, 9, 49.5],
     "color": [0.50, 0.42, 0.35]},
    {"type": "box", "name": "wall", "min": [-80, -3, 90], "max": [80, 40, 92],
     "color": [0.62, 0.32, 0.22]}
  ]
}
)json";

constexpr std::string_view k_smoke_rigs = R"json({
  "camera": {"width": 2048, "height": 858, "focal_px": 1800},
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10},
    {"name": "bg", "interaxial": 1.0, "convergence": 30}
  ]
}
)json";

constexpr BuiltinScene k_scenes[] = {
    {"castle", k_castle_scene, k_castle_rigs, kBuiltinBlendZa, kBuiltinBlendZb},
    {"lines", k_lines_scene, k_lines_rigs, kBuiltinBlendZa, kBuiltinBlendZb},
    {"fog", k_fog_scene, k_fog_rigs, kBuiltinBlendZa, kBuiltinBlendZb},
    {"smoke", k_smoke_scene, k_smoke_rigs, kBuiltinBlendZa, kBuiltinBlendZb},
};

const BuiltinScene& require(std::string_view name) {
    const BuiltinScene* s = find_builtin_scene(name);
    if (!s) throw Error(std::string(name), "not a built-in scene (" + builtin_scene_list() + ")");
    return *s;
}
}  // namespace

std::span<const BuiltinScene> builtin_scenes() { return k_scenes; }

std::string builtin_scene_list() {
    std::string list;
    for (const auto& s : k_scenes) list.append(list.empty() ? "" : ", ").append(s.name);
    return list;
}

const BuiltinScene* find_builtin_scene(std::string_view name) {
    for (const auto& s : k_scenes)
        if (s.name == name) return &s;
    return nullptr;
}

Scene builtin_scene(std::string_view name) {
    const BuiltinScene& s = require(name);
    return parse_scene_text(s.scene_json, "builtin:" + std::string(name) + ".json:");
}

RigSet builtin_rigs(std::string_view name) {
    const BuiltinScene& s = require(name);
    std::string where = "builtin:" + std::string(name) + ".rigs.json:";
    return parse_rig_set(parse_json_text(s.rigs_json, where), where);
}

BlendSettings builtin_blend(std::string_view name) {
    const BuiltinScene& s = require(name);
    BlendSettings b;
    b.start = s.blend_za;
    b.end = s.blend_zb;
    return b;
}

RigSet builtin_clipped_rigs(std::string_view name) {
    RigSet rigs = builtin_rigs(name);
    rigs.clips = clip_planes_of_blends({builtin_blend(name)});
    return rigs;
}

}  // namespace multirig
