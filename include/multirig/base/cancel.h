// Stopping a long job from outside (SIGINT, SIGTERM: the CLI's handler; a caller's own flag).
//
// The library keeps no process-wide state: a job is given a flag and checks it between blocks of
// rows; once it is set the job throws Cancelled, which unwinds through the writers, so that every
// temporary file of the unfinished output is removed (io/output_file.h) and nothing is renamed
// into place. Setting the flag is async-signal-safe (a lock-free atomic store).
#pragma once

#include <atomic>
#include <stdexcept>

namespace multirig {

/// A stop request: 0 = none, else why (the CLI stores the signal number).
using CancelFlag = std::atomic<int>;

class Cancelled : public std::runtime_error {
public:
    explicit Cancelled(int reason) : std::runtime_error("stopped"), reason_(reason) {}
    /// The flag's value when the job saw it.
    int reason() const { return reason_; }

private:
    int reason_;
};

/// Throws Cancelled when `flag` (may be null: never cancelled) is set.
inline void check_cancel(const CancelFlag* flag) {
    if (!flag) return;
    if (const int reason = flag->load(std::memory_order_relaxed)) throw Cancelled(reason);
}

}  // namespace multirig
