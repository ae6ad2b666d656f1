// One frame of a shot, read to write: the data flow of design.md 5.
//
//   open and check every rig eye's passes (frame_inputs.h) -> plan the outputs (frame_outputs.h)
//   -> for each block of rows: read the block of every input and tidy it (passes merged, radial
//   depth made planar), composite its rows in parallel (compositor.h: hits -> weights and
//   mixing -> over), write the rows to every output -> finish (every output renamed into place).
//
// Peak memory depends on the width and the sample density of a block of rows, not on the image
// height. Outputs are written under temporary names and renamed only when the whole frame is
// done; a failure (bad input, full disk) leaves no output of that frame behind and keeps what the
// user had. Every parallel step of a frame runs in one oneTBB arena of `threads` workers.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multirig/base/cancel.h"
#include "multirig/deep/flat_image.h"
#include "multirig/engines/engine.h"
#include "multirig/io/exr_reader.h"
#include "multirig/pipeline/composite_stats.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/stereo_qc.h"

namespace multirig {

/// The knobs of a frame job that the shot does not hold (CLI flags, keyword arguments).
struct FrameJobOptions {
    std::optional<EngineKind> engine;  ///< overrides the shot's engine
    EngineOptions engine_options;      ///< the engine's knobs (quadtree_depth); make_engine checks
    int threads = 0;                   ///< 0: the process's CPU allowance (base/threads.h)
    bool allow_inconsistent = false;
    size_t max_memory = size_t(4) << 30;  ///< cap on the samples of one block of rows (bytes)
    /// Rows read, composited and written together: several ZIP chunks (16 rows) per block let
    /// OpenEXR's pool compress them in parallel; memory grows with it, not with the height.
    int block_rows = 32;
    /// run_frame writes the frame's stamp (frame_stamp.h) once its outputs are in place (the
    /// CLI does).
    bool stamp = false;
    /// Called after each block with (rows done, rows in all).
    std::function<void(int, int)> progress;
    /// Checked before each block (base/cancel.h): once set, run_frame throws Cancelled and the
    /// frame's temporary files are removed. Null: never cancelled.
    const CancelFlag* cancel = nullptr;
    /// The previews' display transform, made once per run (io/display_transform.h: the
    /// command's --ocio, the shot's output.ocio, $OCIO). Null: the shot's output.ocio alone,
    /// opened for the frame.
    std::shared_ptr<const DisplayTransform> display;
};

struct FrameResult {
    int frame = 0;
    /// The frame's camera and rigs (frame_rigs.h): what it was composited with.
    FrameRigs rigs;
    CompositeStats stats;
    ReadReport read;
    std::vector<std::string> warnings;
    std::vector<std::string> written;  ///< files written (final names)
    std::string display;               ///< the previews' display transform (its description)
    double seconds = 0;
    /// The stereo QC of the rows composited (stereo_qc.h), of the output as written (outside its
    /// floating window). Every composite of a FrameSession sets it.
    std::optional<FrameQc> qc;
};

/// Composites `frame` of `shot` to the files its output names (frame numbers expand #### / %04d
/// patterns; ignored when the shot has none). The shot is used as loaded, never parsed again;
/// the frame's camera and rigs are resolved from its renders' headers (frame_rigs.h) when the
/// frame is opened. Throws Error naming the file or JSON path on bad input; nothing is written
/// then.
FrameResult run_frame(const Shot& shot, int frame, const FrameJobOptions& options);

/// One frame composited in memory, no file written.
struct FrameImages {
    /// [eye_index]: the flat rows run_frame writes to the left / right files, over the whole
    /// display window, channels as there (Compositor::output_channels; values in float before
    /// a file would narrow Half channels).
    std::array<FlatImage, 2> eyes;
    FrameResult result;  ///< `written` is empty
};

/// The same steps as run_frame without the outputs: for callers that want arrays (Python, tests).
/// Memory is the whole frame's flat rows (not only a block).
FrameImages composite_frame(const Shot& shot, int frame, const FrameJobOptions& options);

}  // namespace multirig
