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
#include "multirig/pipeline/shot_keys.h"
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
    /// hit_px given, or f*b/zc with the shot's camera (NaN while it has none). A rig that gives
    /// none of interaxial, convergence and hit_px (`given` false) has NaN values until a frame's
    /// renders give them (frame_rigs.h).
    Rig rig;
    std::optional<double> convergence;  ///< zc (scene units) when the rig gives "convergence"
    bool given = true;                  ///< the shot types the rig's values
    EyeInputs eyes[2];                  ///< [eye_index(e)]
};

/// What the shot's "camera" gives (the rest comes from each frame's first render,
/// frame_rigs.h): nothing without a block; width and height with one.
struct CameraSpec {
    bool block = false;
    int width = 0, height = 0;
    std::optional<double> focal_px, cx, cy;  ///< pixels, as given (hfov_deg, mm converted)
};

/// "header_cameras": how the shot's typed values and the renders' headers meet.
enum class HeaderCameras {
    Check,     ///< default: both given, they must agree (frame_rigs.h)
    Override,  ///< the shot's values win, with one warning a frame where the headers differ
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
    /// The file's "camera" (cx, cy the centre unless given), or, once resolved at a frame
    /// (resolve_camera, frame_rigs.h), that frame's.
    std::optional<Camera> camera;
    CameraSpec camera_spec;  ///< what the file's "camera" gives
    HeaderCameras header_cameras = HeaderCameras::Check;
    DepthKind depth = DepthKind::Planar;
    std::vector<ShotRig> rigs;          ///< near to far, at least two
    /// rigs.size() - 1; a keyed value holds its value at its first key until a frame's values
    /// are put in (shot_values_at, shot_keys.h).
    std::vector<BlendSettings> blends;
    std::vector<ShotKey> keys;  ///< the keyed blend and rig values (shot_keys.h)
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
    /// True when some value (the focal length, a rig's) is only in the renders' headers.
    bool needs_headers() const;
};

/// Parses and validates a shot (the JSON of `file`; no file is opened). With `camera_frame`,
/// resolve_camera(shot, *camera_frame) completes it.
Shot parse_shot(const nlohmann::json& j, const std::string& file,
                std::optional<int> camera_frame = std::nullopt);
/// parse_shot of the JSON file `file` (Error "<file>: cannot open file" / "invalid JSON ...").
Shot load_shot(const std::string& file, std::optional<int> camera_frame = std::nullopt);

/// Completes a shot whose camera or rigs are not all typed with the values of `frame`'s renders
/// (frame_rigs.h: resolve_frame_rigs, shot_at_frame); every rig given by convergence gets
/// h = f*b/zc. A shot that types everything gets its keyed values at `frame` (shot_values_at),
/// no render opened (each frame is still checked against its headers when it is composited). Error names the render (missing, not deep) or the JSON path
/// and the attribute.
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
