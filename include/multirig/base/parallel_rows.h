// The one row-parallel helper: every per-row loop in multirig goes through it.
//
// Rows are independent (a cast ray never leaves its slice), so work is split on y with oneTBB.
// `threads` is the one thread knob (threads.h): > 0 a count, <= 0 the process's CPU allowance;
// threads == 1 runs inline on the calling thread (for debugging). A job that calls parallel_rows
// many times (a frame: one call per block and stage) runs inside one arena (`in_thread_arena`),
// which every parallel_rows of the same count then reuses instead of making its own.
// Results must never depend on the thread count: fn(y) may only write state owned by row y.
// Errors neither: when rows throw, the lowest row's exception is rethrown, as a serial loop would
// (rows after it are skipped).
#pragma once

#include <functional>

namespace multirig {

void parallel_rows(int y0, int y1, int threads, const std::function<void(int y)>& fn);

/// Runs fn inside one oneTBB arena of resolve_threads(threads) workers (inline when that is 1),
/// so that the parallel_rows calls it makes share the arena. Never changes process-wide state.
void in_thread_arena(int threads, const std::function<void()>& fn);

}  // namespace multirig
