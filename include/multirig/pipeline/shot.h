// A shot: the camera, the rigs near to far with their renders, the blend intervals, the engine
// and the outputs (docs/shot-file.md).
//
// One load, one parse: parse_shot reads every key once, validates it (errors name the file and
// the JSON path) and resolves every path against the shot's folder; then, only when the shot has
// no "camera", it reads the camera from the header of its first render (rig 0, left eye, first
// pass). That header is the only file a load opens. The Shot it returns is complete (camera set,
// every rig's HIT known), and the frame job takes it as it is.
#pragma once

#include <OpenEXR/ImfForward.h>

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/engines/engine.h"
#include "multirig/stereo/camera.h"

namespace multirig {

class DeepExrReader;

enum class DepthKind { Planar, Radial };

/// The renders of one eye of a rig: one or more passes (merged before compositing), each a file
/// name pattern; or one multi-view file (`views`) whose view `left` / `right` is read.
struct EyeInputs {
    std::vector<std::string> passes;  ///< resolved path patterns
    std::string view;                 ///< "" or "left"/"right" when passes come from `views`
};

struct ShotRig {
    Rig rig;                            ///< hit_px given, or f*b/zc with the shot's camera
    std::optional<double> convergence;  ///< zc (scene units) when the rig gives "convergence"
    EyeInputs eyes[2];                  ///< [eye_index(e)]
};

struct ShotOutput {
    std::string left, right, stereo, preview;  ///< resolved path patterns ("" = not written)
    bool deep = false;
    bool parallax = false;
};

struct Shot {
    std::string file;  ///< the shot file, as given
    Camera camera;     ///< the file's "camera", or the first render's (see above)
    DepthKind depth = DepthKind::Planar;
    std::vector<ShotRig> rigs;          ///< near to far, at least two
    std::vector<BlendSettings> blends;  ///< rigs.size() - 1
    EngineKind engine = EngineKind::Auto;
    ShotOutput output;

    /// True when any input or output name holds a frame pattern.
    bool has_frame_patterns() const;
    /// The rigs near to far (what the compositor and the analysis take).
    std::vector<Rig> rig_list() const;
};

/// Parses and validates a shot (the JSON of `file`). `frame` is the frame whose first render
/// gives the camera when the shot has none; without it that render's name may not hold a frame
/// pattern (Error "<file>: camera: ... give --frames ..."). Errors name the file and JSON path,
/// or the render (missing, not deep, no multirig:focal_px).
Shot parse_shot(const nlohmann::json& j, const std::string& file,
                std::optional<int> frame = std::nullopt);
/// parse_shot of the JSON file `file` (Error "<file>: cannot open file" / "invalid JSON ...").
Shot load_shot(const std::string& file, std::optional<int> frame = std::nullopt);

/// The checks that need the whole shot (validate_blends: order of the blends, disparity
/// consistency against the camera and rigs). Returns the warnings (inconsistent blends when
/// allow_inconsistent); Error "<file>: blends[m]..." otherwise. The compositor runs the same
/// checks when it is made, so a frame job needs no separate call.
std::vector<std::string> validate_shot(const Shot& shot, bool allow_inconsistent);

/// Opens pass `pass` of `in` for eye `e` at `frame` (frame patterns expanded): Error(path,
/// "missing input (no such file)") when absent, else DeepExrReader's errors. A multi-view file
/// named under left/right (in.view == "") is read at the eye's own view, not silently at its first.
std::unique_ptr<DeepExrReader> open_render(const EyeInputs& in, size_t pass, Eye e, int frame,
                                           size_t max_memory);

/// The focal length (pixels) a render records in `multirig:focal_px` (double or float, as
/// `multirig render` writes it), or nullopt.
std::optional<double> render_focal_px(const Imf::Header& header);

}  // namespace multirig
