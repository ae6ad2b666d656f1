// The flatten job (`multirig flatten`): deep images merged as render passes of one camera and
// flattened front to back ("over"), read, flattened and written in blocks of rows so that memory
// follows the image width, not its height.
//
// - Merge: OpenEXR's (the concatenation of each pixel's samples, deep_merge.h), made tidy pixel by
//   pixel while flattening (flatten.h), which equals flattening merge_passes()'s tidy image.
// - Every input must have the same display window; the data window written is the union of the
//   inputs' data windows (over every view written). Output channels: flat_channel_specs of the
//   merge (colour channels, A, Z float); uint channels (ids) are dropped (FlattenStats).
// - Output by extension (case-insensitive):
//   .exr  flat EXR, ZIP, the first input's non-structural attributes passed on plus
//         multirig:version. Multi-view (parts left and right) when view is "all", or when view is
//         "" and the first input has more than one view; one view otherwise.
//   .png  8-bit sRGB RGBA preview of the display window (pixels outside the data window are
//         transparent; missing G, B are R), one view.
// - Views: "" = each file's default view, a view name ("left", "right", ...), or "all" (left and
//   right, which the first input must both have). The first input decides whether there are views.
// - The output obeys the rules of every output (io/output_file.h): a name not empty, without
//   control characters, ending in .exr or .png, and not one of the inputs (Error "-o: ..."); a
//   missing folder is made.
// Errors: Error naming the input file (also for merge errors, which the merge names by pass), the
// output, or the option as the CLI spells it ("-o", "--view", "--block-rows"); the output is
// written under a temporary name, so a failure leaves nothing at the output path.
// Threads: options.threads (0: the process's CPU allowance); the pixels depend neither on it nor on
// block_rows.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "multirig/base/cancel.h"
#include "multirig/io/display_transform.h"
#include "multirig/deep/flatten.h"
#include "multirig/io/exr_reader.h"

namespace multirig {

struct FlattenJobOptions {
    std::string view;                     ///< "", a view name, or "all" (see above)
    /// Bytes one read of one input may hold (ReadOptions), and one block of the flat output:
    /// blocks have fewer than block_rows rows where the image is wide, and an image whose one row
    /// exceeds it is an Error naming the first input.
    size_t max_memory = size_t(4) << 30;
    int threads = 0;
    int block_rows = 64;  ///< rows read and flattened at a time (>= 1)
    /// Checked before each block (base/cancel.h): once set, the job throws Cancelled and the
    /// output's temporary file is removed. Null: never cancelled.
    const CancelFlag* cancel = nullptr;
    /// A PNG output's display transform (io/display_transform.h; default: multirig's sRGB).
    DisplayTransform display;
};

struct FlattenJobResult {
    FlattenStats stats;
    /// What reading fixed in each input, per view written: reports[v][k] is inputs[k]'s.
    std::vector<std::vector<ReadReport>> reports;
};

/// Flattens `inputs` (at least one deep OpenEXR file) into `output` (see above).
FlattenJobResult run_flatten_job(const std::vector<std::string>& inputs, const std::string& output,
                                 const FlattenJobOptions& options);

}  // namespace multirig
