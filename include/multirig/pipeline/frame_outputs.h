// The files one frame writes (design.md 3.5): the write stage of the frame job.
//
// Planned from the shot's output names (frame patterns expanded), written block by block (each
// file on its own task), and put in place only when all are complete: every file is written
// under a temporary name; finish() completes them all and only then renames them, so a failure
// (bad input, full disk) leaves none of the frame's outputs behind and keeps what the user had.
// Flat and multi-view EXRs carry multirig:* attributes recording the rig parameters and the tool
// version, and pass on each eye's own render's standard attributes. Every EXR also carries the
// frame's stereo QC (multirig:qc.*, stereo_qc.h), known only once the pixels are written: placed
// as placeholders when the files are created and set by finish(), before the renames; and says
// which floating window its pixels have (multirig:floating_window, multirig:masked_left_px and
// multirig:masked_right_px; the deep files: none).
// The blocks come masked (stereo_qc.h: apply_floating_window) when the shot has a window.
//
// Thread safety: one FrameOutputs per frame; write_block writes its files in parallel.
#pragma once

#include <array>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multirig/io/output_file.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/pipeline/qc_settings.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/shot_files.h"

namespace multirig {

class FlatExrWriter;
class DeepExrWriter;
class MultiViewExrWriter;
class StereoPreviewWriter;

/// The outputs' channels (Compositor::output_channels, deep_output_channels).
struct FrameChannels {
    std::vector<ChannelSpec> flat, deep;
};

class FrameOutputs {
public:
    /// Creates every planned file under its temporary name (folders made as needed).
    /// pass_on[e]: the header whose standard attributes eye e's files carry (the stereo file
    /// carries the left eye's). `threads` (resolved) code the flat files' chunks.
  FrameOutputs(const OutputPlan& plan, const Shot& shot, const FrameChannels& channels,
               const std::array<const Imf::Header*, 2>& pass_on, const DisplayTransform& display,
               int threads, FloatingWidths window = {});
  ~FrameOutputs();

  /// The next block of rows of both eyes, to every file.
  void write_block(const std::array<Compositor::EyeRows, 2>& rows, int threads);
  /// Completes every file under its temporary name, sets its `qc` doubles (the names
  /// FrameQc::header_number_names gives), then renames them all into place.
  void finish(const std::map<std::string, double>& qc);

private:
    std::array<std::unique_ptr<FlatExrWriter>, 2> flat_;
    std::array<std::unique_ptr<DeepExrWriter>, 2> deep_;
    std::unique_ptr<MultiViewExrWriter> stereo_;
    std::unique_ptr<StereoPreviewWriter> preview_;
};

}  // namespace multirig
