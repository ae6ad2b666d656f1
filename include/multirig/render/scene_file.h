// Scene files (JSON) for the procedural renderer; the format is documented in docs/scenes.md.
//
// {"name": "...", "objects": [ {"type": "plane" | "sphere" | "box" | "volume", ...}, ... ]}
// Errors are multirig::Error naming the JSON path, e.g. "castle.json: objects[2].radius: must be
// > 0". Unknown keys are errors (a typo must not be silently ignored).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "multirig/render/scene.h"

namespace multirig {

/// `where` is the JSON path of `j` including the file, e.g. "castle.json:".
Scene parse_scene(const nlohmann::json& j, const std::string& where);
/// Parses JSON text (a syntax error is an Error naming `where`).
Scene parse_scene_text(std::string_view text, const std::string& where);
Scene load_scene(const std::string& path);

}  // namespace multirig
