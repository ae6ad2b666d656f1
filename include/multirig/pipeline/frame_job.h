// One frame of a shot, read to write: the data flow of DESIGN.md 5.
//
//   open every rig eye's passes -> for each block of rows: read the block of every input (all
//   rigs, both eyes), merge passes, convert radial depth, composite the rows in parallel, write
//   the rows to every output, free the block.
//
// Peak memory depends on the width and the sample density of a block of rows, not on the image
// height. Outputs are written under temporary names and renamed only when the whole frame is
// done; a failure (bad input, full disk) leaves no output of that frame behind and keeps what the
// user had.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "multirig/pipeline/composite_stats.h"
#include "multirig/io/exr_reader.h"
#include "multirig/pipeline/shot.h"

namespace multirig {

struct FrameJobOptions {
    std::optional<EngineKind> engine;  ///< overrides the shot's engine
    int threads = 0;                   ///< 0: the process's CPU allowance (base/threads.h)
    bool allow_inconsistent = false;
    size_t max_memory = size_t(4) << 30;  ///< cap on the samples of one block of rows (bytes)
    /// Rows read, composited and written together: several ZIP chunks (16 rows) per block let
    /// OpenEXR's pool compress them in parallel; memory grows with it, not with the height.
    int block_rows = 32;
    int quadtree_depth = 7;
    /// Write the frame's stamp (frame_stamp.h) once its outputs are in place (the CLI does).
    bool stamp = false;
    /// Called after each block with (rows done, rows in all).
    std::function<void(int, int)> progress;
};

struct FrameResult {
    int frame = 0;
    CompositeStats stats;
    ReadReport read;
    std::vector<std::string> warnings;
    std::vector<std::string> written;  ///< files written (final names)
    double seconds = 0;
};

/// Composites `frame` of `shot` (frame numbers expand #### / %04d patterns; ignored when the
/// shot has none). Throws Error naming the file or JSON path on bad input.
FrameResult run_frame(const Shot& shot, int frame, const FrameJobOptions& options);

/// Loads a shot whose camera may come from the renders' headers (then `frame`'s first input of
/// the first rig is read for it): the returned shot always has a camera.
Shot load_shot_with_camera(const std::string& file, int frame);

/// The camera of a shot: its own, or one made from the first input's header (display window
/// and the multirig:focal_px attribute written by `multirig render`).
Camera shot_camera(const Shot& shot, int frame);

}  // namespace multirig
