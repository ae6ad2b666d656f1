#include "multirig/base/parallel_rows.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>

#include "multirig/base/threads.h"

namespace multirig {

void in_thread_arena(int threads, const std::function<void()>& fn) {
    const int n = resolve_threads(threads);
    if (n == 1 || tbb::this_task_arena::max_concurrency() == n) {
        fn();
        return;
    }
    // No more slots than TBB has workers for (its max_allowed_parallelism, the CPUs by default):
    // the extra ones would never be filled, and asking for them prints a "TBB Warning" line on
    // stderr (--threads 1024).
    const int most =
        int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    tbb::task_arena arena(std::min(n, std::max(most, 1)));
    arena.execute(fn);
}

void parallel_rows(int y0, int y1, int threads, const std::function<void(int y)>& fn) {
    if (y1 <= y0) return;
    const int n = resolve_threads(threads);
    if (n == 1 || y1 - y0 == 1) {
        for (int y = y0; y < y1; ++y) fn(y);
        return;
    }
    // The error a caller sees is the first row's, as in a serial loop, not whichever thread
    // threw first: a damaged file's message (which chunk) must not depend on the scheduling.
    // Rows after a row that threw are skipped; rows before it still run, since one of them may
    // throw and take its place.
    std::atomic<int> first_failed{y1};
    std::exception_ptr error;
    std::mutex error_mutex;
    in_thread_arena(n, [&] {
        tbb::parallel_for(tbb::blocked_range<int>(y0, y1), [&](const tbb::blocked_range<int>& r) {
            for (int y = r.begin(); y < r.end() && y < first_failed.load(); ++y) {
                try {
                    fn(y);
                } catch (...) {
                    const std::lock_guard<std::mutex> lock(error_mutex);
                    if (y < first_failed.load()) {
                        first_failed.store(y);
                        error = std::current_exception();
                    }
                }
            }
        });
    });
    if (error) std::rethrow_exception(error);
}

}  // namespace multirig
