// A frame session: one frame's inputs opened once, composited as many times as the caller asks,
// with the shot's blends or others (design.md 5).
//
// A session checks every input of the frame when it is made (frame_inputs.h), before anything is
// written. SessionRows::Stream reads the tidy rows block by block for each composite and frees
// them (memory is one block: the frame job); SessionRows::Keep reads them all once and keeps
// them, so that a composite after the first reads nothing (the tune page, Python's arrays).
// Each composite goes block by block: read (or take the kept block) -> composite the block's rows
// (compositor.h) -> hand the block to every sink (the file writers, a QC pass, a frame image).
// A RowSubset composites every k-th row only (a preview): each row is its own slice and exact,
// the same as in a whole frame, and is handed to the sinks as a block of one row.
// Every composite also measures the stereo QC of what it hands over (stereo_qc.h: a
// QcAccumulator over the blocks, one pass, into FrameResult::qc), after masking the blocks with
// the floating window it is given (write() and images() give the shot's output.floating_window;
// "auto" measures the frame first: one more composite, nothing written).
//
// Thread safety: one composite at a time per session (the kept rows are shared read-only, the
// input readers are not). Every parallel step of a call runs in one oneTBB arena of the session's
// thread count.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/pipeline/frame_inputs.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_outputs.h"

namespace multirig {

/// The rows of a frame a composite covers: every `step`-th row from `first` (0 <= first < step).
/// The default is every row.
struct RowSubset {
    int step = 1;
    int first = 0;

    bool all() const { return step == 1; }
    bool has(int y) const { return y >= first && (y - first) % step == 0; }
    /// The rows of [0, height) it holds.
    int count(int height) const;
    /// Error naming `where` unless step >= 1 and 0 <= first < step.
    void check(const std::string& where) const;
};

/// Takes each composited block of both eyes, in row order (out[eye_index(e)]; each EyeRows'
/// data window names its rows). Under a RowSubset other than all(), a block is one row.
using BlockSink = std::function<void(const std::array<Compositor::EyeRows, 2>&)>;

enum class SessionRows {
    Stream,  ///< read for each composite, block by block, and freed (memory: one block)
    Keep,    ///< read once when the session is made, and kept (memory: the frame's samples)
};

class FrameSession {
  public:
    /// Opens and checks every pass of every rig eye of `shot` at `frame` (Error names the file);
    /// Keep also reads every row. The shot must have its camera (shot.h: resolve_camera) and
    /// outlive the session. options.threads is resolved here.
    FrameSession(const Shot& shot, int frame, const FrameJobOptions& options, SessionRows rows);
    ~FrameSession();
    FrameSession(FrameSession&&) noexcept;

    /// The shot with this frame's camera and rigs (frame_rigs.h), resolved when it was opened.
    const Shot& shot() const { return *shot_; }
    const FrameRigs& frame_rigs() const { return inputs_->frame_rigs(); }
    int frame() const { return frame_; }
    /// The options, threads resolved.
    const FrameJobOptions& options() const { return options_; }

    /// The compositor of the shot's rigs with `blends` (validated: Error names
    /// "<shot file>:blends[m]..."), its warnings added to `result`.
    Compositor compositor(const std::vector<BlendSettings>& blends, bool deep_output,
                          FrameResult& result) const;
    /// The outputs' channels for `compositor`, from the inputs' channel lists.
    FrameChannels channels(const Compositor& compositor, FrameResult& result) const;

    /// A result to composite into: the frame, the inputs' warnings and (Keep) the read report.
    FrameResult new_result() const;
    /// Composites `rows` with `compositor`, block by block in row order, masks each block with
    /// `window` (apply_floating_window) and hands it to every sink; adds the stats, reads and
    /// warnings to `result` and sets result.qc (the QC of the masked blocks, the shot's limits).
    /// `cancel` (may be null, beside options().cancel) is checked before each block: Cancelled.
    void composite(const Compositor& compositor, const RowSubset& rows,
                   const std::vector<BlockSink>& sinks, const CancelFlag* cancel,
                   FrameResult& result, const FloatingWidths& window = {});
    /// The masks of the shot's output.floating_window for `compositor`'s frame: none, the
    /// width given, or "auto": each edge's FrameQc::fix_widths, measured by a composite of the
    /// whole frame (nothing written; at most half the width, with a warning in `result`).
    /// `cancel` (may be null) is checked before each block of that composite: Cancelled.
    FloatingWidths floating_window(const Compositor& compositor, FrameResult& result,
                                   const CancelFlag* cancel = nullptr);

    /// Both eyes' flat images with `blends` over the whole display window (rows outside `rows`
    /// are zero), no file written: the rows run_frame would write.
    FrameImages images(const std::vector<BlendSettings>& blends, const RowSubset& rows = {},
                       const CancelFlag* cancel = nullptr);
    /// Writes the frame's outputs with the shot's blends (run_frame's steps, without the stamp),
    /// handing every block to `sinks` as well.
    FrameResult write(const std::vector<BlockSink>& sinks = {});
    /// The stereo QC write() would give (result.qc: the shot's blends, floating window and
    /// limits), no file written.
    FrameResult measure_qc();

  private:
    struct KeptBlock {
        int y0 = 0, y1 = 0;
        RigRows rows;
    };
    template <class Steps>
    FrameResult timed(Steps&& steps);
    // composite()'s two ways through the frame: every row (block by block, one handed while
    // the next composites), or a subset (rows gathered over blocks).
    using Hand = std::function<void(std::array<Compositor::EyeRows, 2>&)>;
    void composite_every_row(const Compositor& compositor, const Hand& hand,
                             const CancelFlag* cancel, FrameResult& result);
    void composite_row_subset(const Compositor& compositor, const RowSubset& rows,
                              const Hand& hand, const CancelFlag* cancel, FrameResult& result);

    std::unique_ptr<Shot> shot_;  // the frame's (on the heap: a moved session keeps it)
    int frame_;
    FrameJobOptions options_;
    std::unique_ptr<FrameInputs> inputs_;
    std::vector<KeptBlock> kept_;  // empty: Stream
    bool keep_ = false;
    FrameResult opened_;  // the inputs' warnings, the kept rows' read report, opening's seconds
};

}  // namespace multirig
