// The frames of a shot that `multirig tune` keeps (docs/tune.md, "Frames"): each frame's renders
// read once into a FrameSession (SessionRows::Keep) by one loader thread in the background, so
// that the page's current image stays while another frame is read.
//
// - Bounded memory: at most `capacity` frames are kept (each holds its samples: about 0.4 GiB
//   for castle 2048x858); past that the kept frame farthest from the current one is dropped.
// - Prefetch: the current frame first, then its neighbours in the range, nearest first. A
//   neighbour is read only when no composite has run for kPrefetchIdle (reading competes with
//   compositing for the cores); the frame someone waits for is read at once.
// - A frame no longer wanted while it is read (the page moved far away) is cancelled.
// - Each frame's camera and rigs are its own (frame_rigs.h): frame_shot() resolves them from
//   the renders' headers alone, so that the page's values can be checked before the frame is
//   read.
//
// Thread safety: every call may run on any thread at once. A kept FrameSession is shared: the
// caller runs one composite at a time on it (frame_session.h).
#pragma once

#include <chrono>
#include <condition_variable>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "multirig/pipeline/frame_session.h"

namespace multirig {

/// Frames a tune session keeps by default: the current one and a neighbour on each side.
inline constexpr size_t kTuneKeptFrames = 3;

class TuneFrames {
  public:
    /// Prefetch waits until no composite has run for this long.
    static constexpr std::chrono::milliseconds kPrefetchIdle{150};

    /// `shot` (must outlive this) at each of `frames` (the range, in order, not empty), read
    /// with `options` (its cancel is replaced by the loader's own flag).
    TuneFrames(const Shot& shot, std::vector<int> frames, const FrameJobOptions& options,
               size_t capacity = kTuneKeptFrames);
    ~TuneFrames();  // cancels the read in progress and joins the loader
    TuneFrames(const TuneFrames&) = delete;
    TuneFrames& operator=(const TuneFrames&) = delete;

    const std::vector<int>& frames() const { return frames_; }
    bool in_range(int frame) const;

    /// `frame` read and kept: makes it the current frame (focus) and waits for its read. Throws
    /// the read's Error, or Cancelled when `cancel` (may be null) is set while it waits.
    std::shared_ptr<FrameSession> get(int frame, const CancelFlag* cancel);
    /// Makes `frame` the current one: what the loader reads next and what it keeps.
    void focus(int frame);
    /// The shot with `frame`'s camera and rigs from its renders' headers (frame_rigs.h; no rows
    /// read), remembered. Error as resolve_frame_rigs.
    std::shared_ptr<const Shot> frame_shot(int frame);

    /// A composite runs (prefetch waits) between begin_composite and end_composite.
    void begin_composite();
    void end_composite();

    /// The frames kept now, in order.
    std::vector<int> kept() const;

  private:
    using Clock = std::chrono::steady_clock;
    void loop();
    // The frames the loader should hold, current first, then neighbours nearest first.
    std::vector<int> wanted_locked() const;
    std::optional<int> next_to_read_locked() const;
    bool may_prefetch_locked(Clock::time_point& until) const;
    void keep_locked(int frame, std::shared_ptr<FrameSession> session);
    size_t index_of(int frame) const;

    const Shot& shot_;
    const std::vector<int> frames_;
    FrameJobOptions options_;
    const size_t capacity_;

    mutable std::mutex mutex_;
    std::condition_variable changed_;
    int current_;
    std::map<int, std::shared_ptr<FrameSession>> kept_;
    std::map<int, std::exception_ptr> failed_;  // reads that failed, until the focus moves
    std::map<int, std::shared_ptr<const Shot>> shots_;  // frame_shot's, bounded
    std::optional<int> reading_;
    CancelFlag read_cancel_{0};
    int composites_ = 0;
    Clock::time_point last_composite_{};
    bool stopping_ = false;
    std::thread loader_;
};

}  // namespace multirig
