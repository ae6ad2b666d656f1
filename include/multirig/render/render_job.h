// Rendering to files, as `multirig render` and `multirig demo` write them: the deep renders of a
// rig set (every rig, every eye) and the curved-ray ground truth of a shot (both eyes).
//
// Deep renders (render_deep_files): DIR/<rig>.<eye>.exr, or with `multiview` DIR/<rig>.exr holding
// the parts "left" and "right" (exr_writer.h). Deep scanline, ZIPS, deepImageState TIDY (the
// renderer's samples are tidy by construction, deep_renderer.h), channels deep_render_channels().
// Rendered and written kRenderBlockRows rows at a time, so memory follows the image width, not its
// height. Header attributes: multirig:version, scene, rig, eye (not in a multi-view file), seed,
// spp, focal_px, cx, cy (pixels), interaxial (scene units), hit_px (pixels), when asked and
// finite, convergence (scene units) and, for a rig with clipping planes (RigSet::clips), near and
// far (planar z; far may be infinite).
//
// Ground truth (render_truth_files): DIR/truth.left.exr and DIR/truth.right.exr, flat R G B A Z
// (float) of render_curved over the whole frame, with the caller's attributes plus
// multirig:version, eye, focal_px and spp.
//
// Both make DIR (and its parents) when missing, after every check, so that bad input leaves nothing
// behind; every file is written under a temporary name and renamed when complete (OutputFile).
// Errors: Error naming the file (or the rig, for a name that cannot be a file name).
// Threads: the options' `threads` (0: the process's CPU allowance); output does not depend on it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "multirig/base/cancel.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/exr_writer.h"
#include "multirig/render/curved_truth.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/render/scene.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {

/// Rows rendered and written per block of a deep render file.
inline constexpr int kRenderBlockRows = 32;

/// One file written.
struct RenderedFile {
    std::string name;      ///< inside DIR, e.g. "fg.left.exr"
    std::string path;      ///< DIR / name
    uint64_t samples = 0;  ///< deep samples written (0 for a flat truth file)
    double seconds = 0;    ///< wall time rendering and writing it
};

/// Progress of a job, one call per file; either may be empty.
struct RenderProgress {
    std::function<void(const std::string& name)> started;  ///< before the file is rendered
    std::function<void(const RenderedFile&)> written;      ///< once it is in place
};

struct DeepRenderFilesOptions {
    std::string scene_label;  ///< multirig:scene (a built-in scene's name or the scene file's)
    RenderOptions render;     ///< spp, seed (both also written as attributes), threads
    bool multiview = false;   ///< one file per rig with parts left and right
    /// Write multirig:convergence (the demo's renders do not carry it: their headers stay those
    /// of earlier versions).
    bool convergence_attribute = true;
    /// Where the rig centre stands in the world of the headers' poses (worldToCamera): a camera
    /// move (camera_move.h) renders the scene translated into the camera's space and records
    /// the pose here.
    Imath::V3d rig_centre{0.0};
    /// Where the rigs came from, for errors on their names: a rigs file ("FILE:") or an option.
    std::string rigs_where = "--rigs";
    RenderProgress progress;
    /// Checked between blocks of rows (Cancelled: the unfinished file's temporary is removed).
    const CancelFlag* cancel = nullptr;
};

/// The file names render_deep_files writes for `rigs`, in the order it writes them (rig by rig,
/// left before right).
std::vector<std::string> deep_render_file_names(const RigSet& rigs, bool multiview);

/// Renders every rig of `rigs` (camera rigs.camera, frame [0, W) x [0, H)) into DIR. A rig name
/// that cannot be a file name ('/', '\\', '.', '..', a leading '.') is an Error at
/// json_path(rigs_where, "rigs[k].name"), raised before anything is made.
std::vector<RenderedFile> render_deep_files(const Scene& scene, const RigSet& rigs,
                                            const std::filesystem::path& dir,
                                            const DeepRenderFilesOptions& options);

/// One deep file: rig rigs.rigs[rig], eyes {e} or {Left, Right} (a multi-view file's parts).
struct DeepRenderTarget {
    size_t rig = 0;
    std::vector<Eye> eyes;
    std::string name;  ///< for progress and RenderedFile::name
    std::string path;  ///< where it is written (its folder must exist)
};

/// Renders each target with its rig's clipping planes (rigs.clip(rig), which override
/// options.render.clip), in order. Clipped files also carry multirig:near and multirig:far.
std::vector<RenderedFile> render_deep_targets(const Scene& scene, const RigSet& rigs,
                                              const std::vector<DeepRenderTarget>& targets,
                                              const DeepRenderFilesOptions& options);

struct TruthFilesOptions {
    CurvedRenderOptions render;
    /// Provenance written into both files (e.g. multirig:scene, multirig:shot, multirig:truth).
    ExrAttributes attributes;
    RenderProgress progress;
    /// Checked before each eye's render and before it is written.
    const CancelFlag* cancel = nullptr;
};

struct TruthFiles {
    FlatImage eyes[2];                ///< [eye_index]: the images written
    std::vector<RenderedFile> files;  ///< truth.left.exr, truth.right.exr
};

/// Renders the curved-ray ground truth of the shot (camera, rigs near to far, blends) into DIR.
TruthFiles render_truth_files(const Scene& scene, const Camera& camera,
                              const std::vector<Rig>& rigs,
                              const std::vector<BlendSettings>& blends,
                              const std::filesystem::path& dir, const TruthFilesOptions& options);

}  // namespace multirig
