// TuneFrames (tune_frames.h): the loader thread, what it reads next, what it keeps.
#include "multirig/app/tune/tune_frames.h"

#include <algorithm>
#include <cstdlib>

#include "multirig/base/error.h"
#include "multirig/pipeline/frame_rigs.h"

namespace multirig {

namespace {
// frame_shot's memory: a few headers' worth per frame, dropped wholesale past this many.
constexpr size_t kRememberedShots = 256;
}  // namespace

TuneFrames::TuneFrames(const Shot& shot, std::vector<int> frames, const FrameJobOptions& options,
                       size_t capacity)
    : shot_(shot), frames_(std::move(frames)), options_(options),
      capacity_(std::max<size_t>(1, capacity)) {
    if (frames_.empty()) throw Error("--frames", "no frame to tune");
    current_ = frames_.front();
    options_.cancel = &read_cancel_;
    loader_ = std::thread([this] { loop(); });
}

TuneFrames::~TuneFrames() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
        read_cancel_ = 1;
    }
    changed_.notify_all();
    loader_.join();
}

bool TuneFrames::in_range(int frame) const {
    return std::binary_search(frames_.begin(), frames_.end(), frame);
}

size_t TuneFrames::index_of(int frame) const {
    return size_t(std::lower_bound(frames_.begin(), frames_.end(), frame) - frames_.begin());
}

std::shared_ptr<FrameSession> TuneFrames::get(int frame, const CancelFlag* cancel) {
    if (!in_range(frame)) throw Error("frame", std::to_string(frame) + " is not in the range");
    focus(frame);
    std::unique_lock lock(mutex_);
    for (;;) {
        if (const auto k = kept_.find(frame); k != kept_.end()) return k->second;
        if (const auto f = failed_.find(frame); f != failed_.end()) std::rethrow_exception(f->second);
        check_cancel(cancel);
        // The loader says when a read ends; the timeout only notices `cancel`.
        changed_.wait_for(lock, std::chrono::milliseconds(10));
    }
}

void TuneFrames::focus(int frame) {
    {
        std::lock_guard lock(mutex_);
        if (frame == current_ || !in_range(frame)) return;
        current_ = frame;
        failed_.clear();  // a read that failed is tried again when it is wanted again
        const std::vector<int> wanted = wanted_locked();
        if (reading_ && std::find(wanted.begin(), wanted.end(), *reading_) == wanted.end())
            read_cancel_ = 1;
    }
    changed_.notify_all();
}

std::shared_ptr<const Shot> TuneFrames::frame_shot(int frame) {
    {
        std::lock_guard lock(mutex_);
        if (const auto s = shots_.find(frame); s != shots_.end()) return s->second;
    }
    // The headers are read without the lock: a check never waits for the loader.
    auto shot = std::make_shared<const Shot>(shot_at_frame(shot_, resolve_frame_rigs(shot_, frame)));
    std::lock_guard lock(mutex_);
    if (shots_.size() >= kRememberedShots) shots_.clear();
    shots_.emplace(frame, shot);
    return shot;
}

void TuneFrames::begin_composite() {
    std::lock_guard lock(mutex_);
    ++composites_;
}

void TuneFrames::end_composite() {
    {
        std::lock_guard lock(mutex_);
        --composites_;
        last_composite_ = Clock::now();
    }
    changed_.notify_all();
}

std::vector<int> TuneFrames::kept() const {
    std::lock_guard lock(mutex_);
    std::vector<int> out;
    for (const auto& [frame, session] : kept_) out.push_back(frame);
    return out;
}

std::vector<int> TuneFrames::wanted_locked() const {
    const size_t c = index_of(current_);
    std::vector<int> out{current_};
    for (size_t d = 1; out.size() < capacity_ && (d <= c || c + d < frames_.size()); ++d) {
        if (c + d < frames_.size()) out.push_back(frames_[c + d]);
        if (d <= c && out.size() < capacity_) out.push_back(frames_[c - d]);
    }
    return out;
}

std::optional<int> TuneFrames::next_to_read_locked() const {
    for (const int f : wanted_locked())
        if (!kept_.count(f) && !failed_.count(f)) return f;
    return std::nullopt;
}

// A neighbour is read only while no composite runs and none ran for kPrefetchIdle: else
// `until` is when to look again (the end of the idle time; max() while one runs).
bool TuneFrames::may_prefetch_locked(Clock::time_point& until) const {
    if (composites_ > 0) {
        until = Clock::time_point::max();
        return false;
    }
    until = last_composite_ + kPrefetchIdle;
    return Clock::now() >= until;
}

// Keeps a frame read, then drops the kept frames farthest from the current one past capacity.
void TuneFrames::keep_locked(int frame, std::shared_ptr<FrameSession> session) {
    kept_[frame] = std::move(session);
    const long c = long(index_of(current_));
    while (kept_.size() > capacity_) {
        auto farthest = kept_.begin();
        for (auto k = kept_.begin(); k != kept_.end(); ++k)
            if (std::labs(long(index_of(k->first)) - c) >
                std::labs(long(index_of(farthest->first)) - c))
                farthest = k;
        kept_.erase(farthest);
    }
}

void TuneFrames::loop() {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
        const std::optional<int> next = next_to_read_locked();
        Clock::time_point until;
        if (!next) {
            changed_.wait(lock);
            continue;
        }
        if (*next != current_ && !may_prefetch_locked(until)) {
            if (until == Clock::time_point::max()) changed_.wait(lock);
            else changed_.wait_until(lock, until);
            continue;
        }
        reading_ = *next;
        read_cancel_ = 0;
        lock.unlock();
        std::shared_ptr<FrameSession> session;
        std::exception_ptr error;
        try {
            session = std::make_shared<FrameSession>(shot_, *next, options_, SessionRows::Keep);
        } catch (const Cancelled&) {
        } catch (...) {
            error = std::current_exception();
        }
        lock.lock();
        reading_.reset();
        if (session) keep_locked(*next, std::move(session));
        else if (error) failed_[*next] = error;
        changed_.notify_all();
    }
}

}  // namespace multirig
