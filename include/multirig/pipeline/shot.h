// A shot: the camera, the rigs near to far with their renders, the blend intervals, the engine
// and the outputs (docs/shot-file.md). Parsed and validated here; input files are not opened
// (that is the frame job's business), but every path is resolved against the shot's folder.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/stereo/camera.h"
#include "multirig/engines/engine.h"

namespace multirig {

enum class DepthKind { Planar, Radial };

/// The renders of one eye of a rig: one or more passes (merged before compositing), each a file
/// name pattern; or one multi-view file (`views`) whose view `left` / `right` is read.
struct EyeInputs {
    std::vector<std::string> passes;  ///< resolved path patterns
    std::string view;                 ///< "" or "left"/"right" when passes come from `views`
};

struct ShotRig {
    Rig rig;
    EyeInputs eyes[2];  ///< [eye_index(e)]
};

struct ShotOutput {
    std::string left, right, stereo, preview;  ///< resolved path patterns ("" = not written)
    bool deep = false;
    bool parallax = false;
};

struct Shot {
    std::string file;               ///< the shot file, as given
    std::optional<Camera> camera;   ///< absent: from the first input's header
    DepthKind depth = DepthKind::Planar;
    std::vector<ShotRig> rigs;      ///< near to far, at least two
    std::vector<BlendSettings> blends;  ///< rigs.size() - 1
    EngineKind engine = EngineKind::Auto;
    ShotOutput output;

    /// True when any input or output name holds a frame pattern.
    bool has_frame_patterns() const;
};

/// Parses a shot file. Errors name the file and the JSON path. The rigs' HIT from `convergence`
/// needs the focal length: when the camera comes from the headers, pass it as `header_camera`
/// (parse_shot is then called again by the frame job with it).
Shot parse_shot(const nlohmann::json& j, const std::string& file,
                const std::optional<Camera>& header_camera = std::nullopt);
Shot load_shot(const std::string& file, const std::optional<Camera>& header_camera = std::nullopt);

}  // namespace multirig
