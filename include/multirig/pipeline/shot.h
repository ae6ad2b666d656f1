// A shot: the camera, the rigs near to far with their renders, the blend intervals, the engine
// and the outputs (docs/shot-file.md).
//
// One parse: parse_shot reads every key once, validates it (errors name the file and the JSON
// path) and resolves every path against the shot's folder, without opening any file. A shot
// whose file has no "camera" takes it from the header of its first render (rig 0, left eye,
// first pass) at a frame: resolve_camera, or load_shot / parse_shot given that frame, reads it
// once and completes the shot (camera set, the HIT of every rig given by convergence computed).
// The frame job takes a complete shot as it is; loading without a frame (farm and report code
// that only needs names) leaves such a shot without a camera.
#pragma once

#include <OpenEXR/ImfForward.h>

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/engines/engine.h"
#include "multirig/io/display_transform.h"
#include "multirig/pipeline/qc_settings.h"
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
    Rig rig;  ///< hit_px given, or f*b/zc with the shot's camera (NaN while it has none)
    std::optional<double> convergence;  ///< zc (scene units) when the rig gives "convergence"
    EyeInputs eyes[2];                  ///< [eye_index(e)]
};

struct ShotOutput {
    std::string left, right, stereo, preview;  ///< resolved path patterns ("" = not written)
    bool deep = false;
    bool parallax = false;
    /// output.ocio: the previews' OpenColorIO config (resolved), display, view and colour
    /// space; all empty when the shot gives none (docs/shot-file.md, "Colour").
    DisplaySettings ocio;
    /// output.floating_window (qc_settings.h); its width is checked against the camera's once
    /// the shot has one (at most half the width).
    FloatingWindowSetting floating_window;
};

struct Shot {
    std::string file;              ///< the shot file, as given
    /// The folder the relative names were joined to, when it holds a character of a frame
    /// token ('#', '%'; "" otherwise): that part of a name is never searched for the token.
    std::string folder;
    std::optional<Camera> camera;  ///< the file's "camera", or the first render's (see above)
    DepthKind depth = DepthKind::Planar;
    std::vector<ShotRig> rigs;          ///< near to far, at least two
    std::vector<BlendSettings> blends;  ///< rigs.size() - 1
    EngineKind engine = EngineKind::Auto;
    ShotOutput output;
    QcLimits qc;  ///< "qc": the limits the stereo QC judges each frame by (default tv)

    /// True when any input or output name holds a frame pattern.
    bool has_frame_patterns() const;
    /// How much of one of the shot's names is its folder (frame_pattern.h's `literal`).
    size_t literal_length(const std::string& name) const;
    /// One of the shot's names at `frame` (expand_frame, the folder left as it is).
    std::string name_at(const std::string& name, int frame) const;
    /// The rigs near to far (what the compositor and the analysis take).
    std::vector<Rig> rig_list() const;
};

/// Parses and validates a shot (the JSON of `file`; no file is opened). With `camera_frame`,
/// resolve_camera(shot, *camera_frame) completes it.
Shot parse_shot(const nlohmann::json& j, const std::string& file,
                std::optional<int> camera_frame = std::nullopt);
/// parse_shot of the JSON file `file` (Error "<file>: cannot open file" / "invalid JSON ...").
Shot load_shot(const std::string& file, std::optional<int> camera_frame = std::nullopt);

/// Completes a shot that has no camera: the display window of its first render at `frame`
/// (frame patterns expanded), principal point at its centre, focal length from the render's
/// multirig:focal_px; then every rig given by convergence gets h = f*b/zc. No-op when the shot
/// has a camera. Error names the render (missing, not deep) or "<file>: camera" (no
/// multirig:focal_px).
void resolve_camera(Shot& shot, int frame);

/// The camera of a complete shot; Error("<file>: camera", ...) when it was loaded without one.
const Camera& shot_camera(const Shot& shot);

/// The checks that need the whole shot (validate_blends: order of the blends, disparity
/// consistency against the camera and rigs). Returns the warnings (inconsistent blends when
/// allow_inconsistent); Error "<file>: blends[m]..." otherwise. The shot must be complete. The
/// compositor runs the same checks when it is made, so a frame job needs no separate call.
std::vector<std::string> validate_shot(const Shot& shot, bool allow_inconsistent);

/// Opens pass `pass` of `in` (one of `shot`'s eyes) for eye `e` at `frame` (frame patterns
/// expanded): Error(path,
/// "missing input (no such file)") when absent, else DeepExrReader's errors. A multi-view file
/// named under left/right (in.view == "") is read at the eye's own view, not silently at its first.
/// `threads` (threads.h, resolved) decode the reader's chunks.
std::unique_ptr<DeepExrReader> open_render(const Shot& shot, const EyeInputs& in, size_t pass,
                                           Eye e, int frame, size_t max_memory, int threads = 1);

/// The focal length (pixels) a render records in `multirig:focal_px` (double or float, as
/// `multirig render` writes it), or nullopt.
std::optional<double> render_focal_px(const Imf::Header& header);

}  // namespace multirig
